//! Per controller and cell: the success rate and the mean slip distance of the poor foot, from
//! the episode CSV; `cells.csv`; the heatmaps (`map_<controller>.svg`) and the difference maps
//! against `none` (`diff_<controller>.svg`). SVG through plotters' SVG backend, no system
//! fonts.
//!
//! Everything here reads the CSV's printed values, so a merged sweep and the unsharded run
//! give the same numbers, files and figures.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::episode::measured;
use super::table::{Table, write_atomic};

/// One controller's episodes in one cell.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CellStats {
    /// Episodes.
    pub episodes: usize,
    /// Successful episodes (every step, no contact loss, no fall, no error).
    pub successes: usize,
    /// Episodes that failed to run (counted as failures).
    pub errors: usize,
    /// Sum of the poor foot's slip distance over the episodes that ran, m.
    pub slip_sum: f64,
    /// Episodes with a slip distance.
    pub slip_n: usize,
}

impl CellStats {
    /// Success rate in `[0, 1]`, `None` without episodes.
    #[must_use]
    pub fn rate(&self) -> Option<f64> {
        (self.episodes > 0).then(|| self.successes as f64 / self.episodes as f64)
    }

    /// Mean slip distance of the poor foot, m, `None` without episodes that ran.
    #[must_use]
    pub fn mean_slip(&self) -> Option<f64> {
        (self.slip_n > 0).then(|| self.slip_sum / self.slip_n as f64)
    }
}

/// The aggregated sweep.
#[derive(Debug, Clone)]
pub struct Maps {
    /// Controllers, in the sweep's order.
    pub controllers: Vec<String>,
    /// The `mu` grid.
    pub mu: Vec<f64>,
    /// The `f_m` grid, N.
    pub f_m: Vec<f64>,
    /// The poor foot.
    pub poor_foot: String,
    /// `cells[controller][i_mu * n_fm + i_fm]`.
    pub cells: Vec<Vec<CellStats>>,
}

impl Maps {
    /// Aggregates a whole sweep's table.
    ///
    /// # Errors
    /// A malformed row (a number that does not parse, an unknown controller, a cell out of
    /// range).
    pub fn from_table(t: &Table) -> anyhow::Result<Self> {
        let inp = &t.inputs;
        let controllers = inp.controllers.clone();
        let n_cells = inp.n_cells();
        let mut cells = vec![vec![CellStats::default(); n_cells]; controllers.len()];
        let c_cell = t.column("cell")?;
        let c_ctl = t.column("controller")?;
        let c_success = t.column("success")?;
        let c_error = t.column("error")?;
        let c_slip = t.column(&format!("{}_slip_distance_m", inp.poor_foot))?;
        for row in &t.rows {
            let field = |c: usize| row.get(c).map_or("", String::as_str);
            let cell: usize = field(c_cell)
                .parse()
                .map_err(|_| anyhow!("bad cell {:?} in row {row:?}", field(c_cell)))?;
            let k = controllers
                .iter()
                .position(|c| c == field(c_ctl))
                .ok_or_else(|| anyhow!("unknown controller {:?}", field(c_ctl)))?;
            let s = cells[k]
                .get_mut(cell)
                .ok_or_else(|| anyhow!("cell {cell} out of range"))?;
            s.episodes += 1;
            if field(c_success) == "1" {
                s.successes += 1;
            }
            if !field(c_error).is_empty() {
                s.errors += 1;
            }
            if !field(c_slip).is_empty() {
                let v: f64 = field(c_slip)
                    .parse()
                    .map_err(|_| anyhow!("bad slip distance {:?}", field(c_slip)))?;
                s.slip_sum += v;
                s.slip_n += 1;
            }
        }
        Ok(Self {
            controllers,
            mu: inp.mu.clone(),
            f_m: inp.f_m.clone(),
            poor_foot: inp.poor_foot.clone(),
            cells,
        })
    }

    /// Index of the controller called `name`.
    #[must_use]
    pub fn controller(&self, name: &str) -> Option<usize> {
        self.controllers.iter().position(|c| c == name)
    }

    /// The stats of controller `k` in cell `(i_mu, i_fm)`.
    #[must_use]
    pub fn get(&self, k: usize, i_mu: usize, i_fm: usize) -> &CellStats {
        &self.cells[k][i_mu * self.f_m.len() + i_fm]
    }

    /// Writes `cells.csv`: one row per controller and cell with the counts, the success rate,
    /// the mean slip distance of the poor foot and their differences from `none`.
    ///
    /// # Errors
    /// File system errors.
    pub fn write_cells_csv(&self, path: &Path) -> anyhow::Result<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "controller",
            "cell",
            "i_mu",
            "i_fm",
            "poor_mu",
            "poor_fm_n",
            "episodes",
            "successes",
            "errors",
            "success_rate",
            "mean_slip_distance_m",
            "success_rate_minus_none",
            "mean_slip_distance_minus_none_m",
        ])?;
        let none = self.controller("none");
        let opt = |x: Option<f64>| x.map_or_else(String::new, measured);
        for (k, name) in self.controllers.iter().enumerate() {
            for i_mu in 0..self.mu.len() {
                for i_fm in 0..self.f_m.len() {
                    let s = self.get(k, i_mu, i_fm);
                    let base = none.map(|n| self.get(n, i_mu, i_fm));
                    let d_rate = base.and_then(|b| Some(s.rate()? - b.rate()?));
                    let d_slip = base.and_then(|b| Some(s.mean_slip()? - b.mean_slip()?));
                    w.write_record([
                        name.clone(),
                        (i_mu * self.f_m.len() + i_fm).to_string(),
                        i_mu.to_string(),
                        i_fm.to_string(),
                        super::episode::input(self.mu[i_mu]),
                        super::episode::input(self.f_m[i_fm]),
                        s.episodes.to_string(),
                        s.successes.to_string(),
                        s.errors.to_string(),
                        opt(s.rate()),
                        opt(s.mean_slip()),
                        opt(d_rate),
                        opt(d_slip),
                    ])?;
                }
            }
        }
        let bytes = w
            .into_inner()
            .map_err(|e| anyhow!("encoding cells.csv: {e}"))?;
        write_atomic(path, &bytes)
    }

    /// Draws `map_<controller>.svg` for every controller and, when `none` is in the sweep,
    /// `diff_<controller>.svg` for every other; returns the file names written.
    ///
    /// # Errors
    /// File system or drawing errors.
    pub fn draw(&self, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        let slip_max = self
            .cells
            .iter()
            .flatten()
            .filter_map(CellStats::mean_slip)
            .fold(0.0, f64::max)
            .max(1e-6);
        for (k, name) in self.controllers.iter().enumerate() {
            let file = PathBuf::from(format!("map_{name}.svg"));
            let rate: Vec<Option<f64>> = self.cells[k].iter().map(CellStats::rate).collect();
            let slip: Vec<Option<f64>> = self.cells[k].iter().map(CellStats::mean_slip).collect();
            self.figure(
                &dir.join(&file),
                &format!(
                    "{name}: robustness over the true contact of {}",
                    self.poor_foot
                ),
                [
                    Panel {
                        title: "success rate".into(),
                        values: rate,
                        lo: 0.0,
                        hi: 1.0,
                        color: &|v| ramp(&VIRIDIS, v),
                        label: &|v| format!("{v:.2}"),
                    },
                    Panel {
                        title: format!("mean slip distance of {} (m)", self.poor_foot),
                        values: slip,
                        lo: 0.0,
                        hi: slip_max,
                        color: &|v| ramp(&YLORBR, v / slip_max),
                        label: &|v| format!("{v:.3}"),
                    },
                ],
            )?;
            written.push(file);
        }
        let Some(n) = self.controller("none") else {
            return Ok(written);
        };
        for (k, name) in self.controllers.iter().enumerate() {
            if k == n {
                continue;
            }
            let d_rate: Vec<Option<f64>> = self.cells[k]
                .iter()
                .zip(&self.cells[n])
                .map(|(a, b)| Some(a.rate()? - b.rate()?))
                .collect();
            let d_slip: Vec<Option<f64>> = self.cells[k]
                .iter()
                .zip(&self.cells[n])
                .map(|(a, b)| Some(a.mean_slip()? - b.mean_slip()?))
                .collect();
            let d_max = d_slip
                .iter()
                .flatten()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                .max(1e-6);
            let file = PathBuf::from(format!("diff_{name}.svg"));
            self.figure(
                &dir.join(&file),
                &format!("{name} minus none (green: {name} better)"),
                [
                    Panel {
                        title: "success rate difference".into(),
                        values: d_rate,
                        lo: -1.0,
                        hi: 1.0,
                        color: &|v| ramp(&PRGN, 0.5 + 0.5 * v),
                        label: &|v| format!("{v:+.2}"),
                    },
                    Panel {
                        title: format!("slip distance difference of {} (m)", self.poor_foot),
                        values: d_slip,
                        lo: -d_max,
                        hi: d_max,
                        color: &|v| ramp(&PRGN, 0.5 - 0.5 * v / d_max),
                        label: &|v| format!("{v:+.3}"),
                    },
                ],
            )?;
            written.push(file);
        }
        Ok(written)
    }

    fn figure(&self, path: &Path, title: &str, panels: [Panel<'_>; 2]) -> anyhow::Result<()> {
        let root = SVGBackend::new(path, (1300, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let halves = root.split_evenly((1, 2));
        for (area, p) in halves.iter().zip(&panels) {
            self.panel(area, p)?;
        }
        root.present()
            .map_err(plot_err)
            .with_context(|| format!("writing {}", path.display()))
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        p: &Panel<'_>,
    ) -> anyhow::Result<()> {
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(95));
        let (n_mu, n_fm) = (self.mu.len() as i32, self.f_m.len() as i32);
        let mut chart = ChartBuilder::on(&main)
            .caption(&p.title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((0..n_mu).into_segmented(), (0..n_fm).into_segmented())
            .map_err(plot_err)?;
        let mu = &self.mu;
        let fm = &self.f_m;
        let x_fmt = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) => mu
                .get(*i as usize)
                .map_or_else(String::new, |m| format!("{m:.3}")),
            _ => String::new(),
        };
        let y_fmt = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) => fm
                .get(*i as usize)
                .map_or_else(String::new, |m| format!("{m:.1}")),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(self.mu.len())
            .y_labels(self.f_m.len())
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(format!("true mu of {}", self.poor_foot))
            .y_desc(format!("true f_m of {} (N)", self.poor_foot))
            .draw()
            .map_err(plot_err)?;
        let cells = (0..n_mu).flat_map(|i| (0..n_fm).map(move |j| (i, j)));
        let value = |i: i32, j: i32| p.values[i as usize * self.f_m.len() + j as usize];
        chart
            .draw_series(cells.clone().map(|(i, j)| {
                let c = value(i, j).map_or(RGBColor(200, 200, 200), |v| (p.color)(v));
                Rectangle::new(
                    [
                        (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                        (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
                    ],
                    c.filled(),
                )
            }))
            .map_err(plot_err)?;
        let centre = Pos::new(HPos::Center, VPos::Center);
        chart
            .draw_series(cells.map(|(i, j)| {
                let (text, ink) = match value(i, j) {
                    Some(v) => ((p.label)(v), ink_on((p.color)(v))),
                    None => ("-".to_string(), &BLACK),
                };
                Text::new(
                    text,
                    (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                    TextStyle::from(("sans-serif", 11)).color(ink).pos(centre),
                )
            }))
            .map_err(plot_err)?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(55)
            .margin_right(10)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..1.0, p.lo..p.hi)
            .map_err(plot_err)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(5)
            .draw()
            .map_err(plot_err)?;
        let steps = 64;
        cb.draw_series((0..steps).map(|s| {
            let a = p.lo + (p.hi - p.lo) * s as f64 / steps as f64;
            let b = p.lo + (p.hi - p.lo) * (s + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], (p.color)(0.5 * (a + b)).filled())
        }))
        .map_err(plot_err)?;
        Ok(())
    }
}

/// One heatmap panel.
struct Panel<'a> {
    title: String,
    /// Per cell (`i_mu * n_fm + i_fm`); `None` is drawn grey.
    values: Vec<Option<f64>>,
    lo: f64,
    hi: f64,
    color: &'a dyn Fn(f64) -> RGBColor,
    label: &'a dyn Fn(f64) -> String,
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

/// Viridis, five anchors.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];
/// Yellow-orange-brown (ColorBrewer YlOrBr), three anchors.
const YLORBR: [(u8, u8, u8); 3] = [(255, 255, 229), (254, 153, 41), (153, 52, 4)];
/// Purple-white-green diverging (ColorBrewer PRGn), three anchors.
const PRGN: [(u8, u8, u8); 3] = [(118, 42, 131), (247, 247, 247), (27, 120, 55)];

/// Piecewise-linear colour ramp over `anchors` at `t` in `[0, 1]` (clamped).
fn ramp(anchors: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (anchors.len() - 1) as f64;
    let i = (x.floor() as usize).min(anchors.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (anchors[i], anchors[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Black or white text, whichever reads on `c`.
fn ink_on(c: RGBColor) -> &'static RGBColor {
    let l = 0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2);
    if l > 140.0 { &BLACK } else { &WHITE }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_hit_their_anchors() {
        assert_eq!(ramp(&PRGN, 0.0), RGBColor(118, 42, 131));
        assert_eq!(ramp(&PRGN, 0.5), RGBColor(247, 247, 247));
        assert_eq!(ramp(&PRGN, 1.0), RGBColor(27, 120, 55));
        assert_eq!(ramp(&VIRIDIS, 2.0), RGBColor(253, 231, 37));
        assert_eq!(ramp(&VIRIDIS, f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(*ink_on(RGBColor(68, 1, 84)), WHITE);
        assert_eq!(*ink_on(RGBColor(253, 231, 37)), BLACK);
    }

    #[test]
    fn rates_and_means() {
        let s = CellStats {
            episodes: 4,
            successes: 3,
            errors: 1,
            slip_sum: 0.3,
            slip_n: 3,
        };
        assert_eq!(s.rate(), Some(0.75));
        assert!((s.mean_slip().unwrap() - 0.1).abs() < 1e-15);
        assert_eq!(CellStats::default().rate(), None);
    }
}
