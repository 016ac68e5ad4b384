//! Reading the run directories of `slip-bench climb` (`docs/climbing.md`, "Run directory"):
//! `replay.csv` (required), `events.csv` and `summary.json` (read when present).
//!
//! Every problem is an error naming the file, and for a value its line and column; nothing
//! here panics on bad input.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use magneto_model::Model;
use magneto_model::nalgebra::DVector;

/// A CSV file with a header row, addressed by column name.
#[derive(Debug, Clone)]
pub struct CsvTable {
    /// Where it was read from (for error messages).
    pub path: PathBuf,
    /// The header row.
    pub headers: Vec<String>,
    index: HashMap<String, usize>,
    rows: Vec<csv::StringRecord>,
}

impl CsvTable {
    /// Reads `path`.
    ///
    /// # Errors
    /// A missing or unreadable file, a CSV syntax error or a row of the wrong length (the
    /// message names the file and the line), an empty file or a repeated column name.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let file =
            std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(file);
        let headers: Vec<String> = reader
            .headers()
            .with_context(|| format!("{}: reading the header row", path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.is_empty() || headers.iter().all(String::is_empty) {
            bail!("{}: empty file (no header row)", path.display());
        }
        let mut index = HashMap::new();
        for (i, h) in headers.iter().enumerate() {
            if index.insert(h.clone(), i).is_some() {
                bail!(
                    "{}: column `{h}` appears twice in the header",
                    path.display()
                );
            }
        }
        let mut rows = Vec::new();
        for record in reader.records() {
            rows.push(record.with_context(|| format!("{}: malformed CSV", path.display()))?);
        }
        Ok(Self {
            path: path.to_path_buf(),
            headers,
            index,
            rows,
        })
    }

    /// Number of data rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no data rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Index of the column `name`.
    ///
    /// # Errors
    /// The column is missing (the message names the file and the column).
    pub fn column(&self, name: &str) -> anyhow::Result<usize> {
        self.index
            .get(name)
            .copied()
            .ok_or_else(|| anyhow!("{}: no column `{name}`", self.path.display()))
    }

    /// Line number of data row `row` in the file (1-based; the header is line 1).
    fn line(&self, row: usize) -> u64 {
        self.rows[row]
            .position()
            .map_or(row as u64 + 2, csv::Position::line)
    }

    /// The text of `row`, column `col`.
    ///
    /// # Panics
    /// `row` or `col` out of range (a caller bug: columns come from [`CsvTable::column`]).
    #[must_use]
    pub fn text(&self, row: usize, col: usize) -> &str {
        &self.rows[row][col]
    }

    /// The number in `row`, column `col`; an empty cell is `NaN` (the run directory writes
    /// non-finite values as empty cells).
    ///
    /// # Errors
    /// The cell is not a number (the message names the file, the line and the column).
    pub fn number(&self, row: usize, col: usize) -> anyhow::Result<f64> {
        let s = self.text(row, col).trim();
        if s.is_empty() {
            return Ok(f64::NAN);
        }
        s.parse::<f64>().map_err(|_| {
            anyhow!(
                "{}: line {}, column `{}`: {s:?} is not a number",
                self.path.display(),
                self.line(row),
                self.headers[col]
            )
        })
    }

    /// Like [`CsvTable::number`], and the value must be finite.
    ///
    /// # Errors
    /// Not a number, or empty / non-finite.
    pub fn finite(&self, row: usize, col: usize) -> anyhow::Result<f64> {
        let x = self.number(row, col)?;
        if x.is_finite() {
            Ok(x)
        } else {
            bail!(
                "{}: line {}, column `{}`: a finite number is required, got {:?}",
                self.path.display(),
                self.line(row),
                self.headers[col],
                self.text(row, col)
            )
        }
    }
}

/// A pad's state in `replay.csv` (`<F>_state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootState {
    /// In the contact set, touching, not slipping.
    Stance,
    /// Not in the contact set (swinging).
    Swing,
    /// In the contact set and sliding faster than the slip threshold (5 mm/s).
    Slipping,
    /// In the contact set but farther than the contact-loss distance from its panel.
    Lost,
}

impl FootState {
    /// The name used in `replay.csv` and in the replay's data.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            FootState::Stance => "stance",
            FootState::Swing => "swing",
            FootState::Slipping => "slipping",
            FootState::Lost => "lost",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "stance" => FootState::Stance,
            "swing" => FootState::Swing,
            "slipping" => FootState::Slipping,
            "lost" => FootState::Lost,
            _ => return None,
        })
    }
}

/// One foot's columns of `replay.csv`, one entry per row.
#[derive(Debug, Clone)]
pub struct FootTrack {
    /// Foot name (`AR`, ...).
    pub name: String,
    /// Pad state.
    pub state: Vec<FootState>,
    /// Measured force at the pad centre in the contact frame `C` (net of the magnet), N.
    pub force: Vec<[f64; 3]>,
    /// Friction coefficient the controller believes.
    pub mu_believed: Vec<f64>,
    /// True friction coefficient (the simulator's).
    pub mu_true: Vec<f64>,
    /// Magnetic adhesion the controller believes, N.
    pub f_m_believed: Vec<f64>,
    /// True magnetic adhesion, N.
    pub f_m_true: Vec<f64>,
    /// True tangential pad speed, m/s.
    pub slip_speed: Vec<f64>,
}

/// One row of `events.csv`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EventRecord {
    /// Time, s.
    pub t: f64,
    /// Event kind (`step-completed`, `replan`, `contact-loss`, ...).
    pub event: String,
    /// Foot, empty when none.
    pub foot: String,
    /// Free text.
    pub detail: String,
}

/// One run directory, read and checked against the robot model.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// The directory.
    pub dir: PathBuf,
    /// Controller name (`summary.json`'s `controller`, else the directory's name).
    pub controller: String,
    /// `summary.json` as written, `null` when absent.
    pub summary: serde_json::Value,
    /// Row times, s (strictly increasing).
    pub t: Vec<f64>,
    /// Step phase per row (`hold`, `full-support`, `pre-swing`, `swing`, `post-swing`).
    pub phase: Vec<String>,
    /// Moving foot per row (empty when none).
    pub moving: Vec<String>,
    /// The true configuration per row, in the model's `q` order (`nq` entries).
    pub q: Vec<DVector<f64>>,
    /// Planned CoM (the reference), `W`, m.
    pub com_ref: Vec<[f64; 3]>,
    /// Achieved (measured) CoM, `W`, m.
    pub com: Vec<[f64; 3]>,
    /// Per foot, in the CSV's column order.
    pub feet: Vec<FootTrack>,
    /// `events.csv` (empty when absent).
    pub events: Vec<EventRecord>,
}

/// The columns of the free-flyer in `replay.csv`, in `q` order.
pub const BASE_COLUMNS: [&str; 7] = [
    "base_x_m", "base_y_m", "base_z_m", "base_qx", "base_qy", "base_qz", "base_qw",
];

impl RunRecord {
    /// Reads the run directory `dir` for the robot `model`.
    ///
    /// # Errors
    /// `dir/replay.csv` is missing or malformed (a missing column, a bad number, times that
    /// do not increase, an unknown pad state, a base quaternion far from unit length), or
    /// `events.csv` / `summary.json` exist but are malformed. Every message names the file.
    pub fn load(dir: &Path, model: &Model) -> anyhow::Result<Self> {
        let path = dir.join("replay.csv");
        if !path.is_file() {
            bail!(
                "{}: not found (a run directory of `slip-bench climb` holds replay.csv)",
                path.display()
            );
        }
        let table = CsvTable::read(&path)?;
        if table.is_empty() {
            bail!("{}: no data rows", path.display());
        }
        let c_t = table.column("t_s")?;
        let c_phase = table.column("phase")?;
        let c_moving = table.column("moving_foot")?;
        // q columns in the model's q order: the free-flyer, then `<joint>_rad` per 1-dof joint.
        let mut q_cols = Vec::with_capacity(model.nq);
        for j in &model.joints {
            if j.nq == 7 {
                for c in BASE_COLUMNS {
                    q_cols.push(table.column(c)?);
                }
            } else {
                let name = format!("{}_rad", j.name);
                q_cols.push(table.column(&name).with_context(|| {
                    format!("the model's joint `{}` has no column in replay.csv", j.name)
                })?);
            }
        }
        if q_cols.len() != model.nq {
            bail!(
                "{}: the model has nq = {} but {} configuration columns were found",
                path.display(),
                model.nq,
                q_cols.len()
            );
        }
        let com_cols = |prefix: &str| -> anyhow::Result<[usize; 3]> {
            Ok([
                table.column(&format!("{prefix}_x_m"))?,
                table.column(&format!("{prefix}_y_m"))?,
                table.column(&format!("{prefix}_z_m"))?,
            ])
        };
        let c_com_ref = com_cols("com_ref")?;
        let c_com = com_cols("com")?;
        let foot_names: Vec<String> = table
            .headers
            .iter()
            .filter_map(|h| h.strip_suffix("_state"))
            .map(str::to_string)
            .collect();
        if foot_names.is_empty() {
            bail!("{}: no `<foot>_state` column", path.display());
        }
        let n = table.len();
        let mut rec = RunRecord {
            dir: dir.to_path_buf(),
            controller: String::new(),
            summary: serde_json::Value::Null,
            t: Vec::with_capacity(n),
            phase: Vec::with_capacity(n),
            moving: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            com_ref: Vec::with_capacity(n),
            com: Vec::with_capacity(n),
            feet: Vec::new(),
            events: Vec::new(),
        };
        for row in 0..n {
            let t = table.finite(row, c_t)?;
            if let Some(&prev) = rec.t.last() {
                if t <= prev {
                    bail!(
                        "{}: line {}: t_s = {t} does not increase (previous {prev})",
                        path.display(),
                        table.line(row)
                    );
                }
            }
            rec.t.push(t);
            rec.phase.push(table.text(row, c_phase).to_string());
            rec.moving.push(table.text(row, c_moving).to_string());
            let mut q = DVector::zeros(model.nq);
            for (k, &c) in q_cols.iter().enumerate() {
                q[k] = table.finite(row, c)?;
            }
            let quat_norm = q.rows(3, 4).norm();
            if (quat_norm - 1.0).abs() > 1e-3 {
                bail!(
                    "{}: line {}: the base quaternion has norm {quat_norm}, expected 1",
                    path.display(),
                    table.line(row)
                );
            }
            rec.q.push(q);
            let read3 = |cols: [usize; 3]| -> anyhow::Result<[f64; 3]> {
                Ok([
                    table.number(row, cols[0])?,
                    table.number(row, cols[1])?,
                    table.number(row, cols[2])?,
                ])
            };
            rec.com_ref.push(read3(c_com_ref)?);
            rec.com.push(read3(c_com)?);
        }
        for name in &foot_names {
            let col = |c: &str| table.column(&format!("{name}_{c}"));
            let c_state = col("state")?;
            let c_f = [col("f_x_N")?, col("f_y_N")?, col("f_z_N")?];
            let c_mu_b = col("mu_believed")?;
            let c_mu_t = col("mu_true")?;
            let c_fm_b = col("f_m_believed_N")?;
            let c_fm_t = col("f_m_true_N")?;
            let c_slip = col("slip_speed_mps")?;
            let mut track = FootTrack {
                name: name.clone(),
                state: Vec::with_capacity(n),
                force: Vec::with_capacity(n),
                mu_believed: Vec::with_capacity(n),
                mu_true: Vec::with_capacity(n),
                f_m_believed: Vec::with_capacity(n),
                f_m_true: Vec::with_capacity(n),
                slip_speed: Vec::with_capacity(n),
            };
            for row in 0..n {
                let s = table.text(row, c_state);
                track.state.push(FootState::parse(s).ok_or_else(|| {
                    anyhow!(
                        "{}: line {}, column `{name}_state`: unknown pad state {s:?} \
                         (expected stance, swing, slipping or lost)",
                        path.display(),
                        table.line(row)
                    )
                })?);
                track.force.push([
                    table.number(row, c_f[0])?,
                    table.number(row, c_f[1])?,
                    table.number(row, c_f[2])?,
                ]);
                track.mu_believed.push(table.number(row, c_mu_b)?);
                track.mu_true.push(table.number(row, c_mu_t)?);
                track.f_m_believed.push(table.number(row, c_fm_b)?);
                track.f_m_true.push(table.number(row, c_fm_t)?);
                track.slip_speed.push(table.number(row, c_slip)?);
            }
            rec.feet.push(track);
        }
        let events = dir.join("events.csv");
        if events.is_file() {
            rec.events = read_events(&events)?;
        }
        let summary = dir.join("summary.json");
        if summary.is_file() {
            let text = std::fs::read_to_string(&summary)
                .with_context(|| format!("reading {}", summary.display()))?;
            rec.summary = serde_json::from_str(&text)
                .with_context(|| format!("{}: not valid JSON", summary.display()))?;
        }
        rec.controller = rec
            .summary
            .get("controller")
            .and_then(serde_json::Value::as_str)
            .map(str::to_string)
            .or_else(|| dir.file_name().map(|f| f.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "run".into());
        Ok(rec)
    }
}

fn read_events(path: &Path) -> anyhow::Result<Vec<EventRecord>> {
    let table = CsvTable::read(path)?;
    let c_t = table.column("t_s")?;
    let c_event = table.column("event")?;
    let c_foot = table.column("foot")?;
    let c_detail = table.column("detail")?;
    (0..table.len())
        .map(|row| {
            Ok(EventRecord {
                t: table.finite(row, c_t)?,
                event: table.text(row, c_event).to_string(),
                foot: table.text(row, c_foot).to_string(),
                detail: table.text(row, c_detail).to_string(),
            })
        })
        .collect()
}

/// Order of the controllers of `--controller all` (the paper's four, then the authors' rule).
const CONTROLLER_ORDER: [&str; 5] = ["none", "estimation", "weights", "both", "weights-authors"];

/// The run directories under `dir`: `dir` itself when it holds `replay.csv`, else its
/// subdirectories that do (`climb --controller all`), the paper's controllers first.
///
/// # Errors
/// `dir` does not exist, is not a directory, or neither it nor a subdirectory holds
/// `replay.csv`.
pub fn discover(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if !dir.exists() {
        bail!("run directory {} does not exist", dir.display());
    }
    if !dir.is_dir() {
        bail!(
            "{} is not a directory (expected a run directory)",
            dir.display()
        );
    }
    if dir.join("replay.csv").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut runs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("replay.csv").is_file())
        .collect();
    if runs.is_empty() {
        bail!(
            "{}: no replay.csv here or in a subdirectory (not a run directory of \
             `slip-bench climb`)",
            dir.display()
        );
    }
    let rank = |p: &PathBuf| {
        let name = p
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let r = CONTROLLER_ORDER
            .iter()
            .position(|c| *c == name)
            .unwrap_or(CONTROLLER_ORDER.len());
        (r, name)
    };
    runs.sort_by_key(rank);
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write a test file");
        p
    }

    #[test]
    fn bad_number_names_file_line_and_column() {
        let d = tempfile::tempdir().expect("tempdir");
        let p = write(d.path(), "x.csv", "t_s,a\n0,1\n0.1,abc\n");
        let t = CsvTable::read(&p).expect("reads");
        let c = t.column("a").expect("column a");
        assert_eq!(t.number(0, c).expect("a number"), 1.0);
        let e = t.number(1, c).expect_err("abc is not a number").to_string();
        assert!(
            e.contains("x.csv") && e.contains("line 3") && e.contains("`a`"),
            "{e}"
        );
        let e = t.column("b").expect_err("no column b").to_string();
        assert!(e.contains("x.csv") && e.contains("`b`"), "{e}");
    }

    #[test]
    fn ragged_rows_and_empty_files_are_errors() {
        let d = tempfile::tempdir().expect("tempdir");
        let p = write(d.path(), "ragged.csv", "a,b\n1,2\n3\n");
        let e = format!("{:#}", CsvTable::read(&p).expect_err("ragged"));
        assert!(e.contains("ragged.csv"), "{e}");
        let p = write(d.path(), "empty.csv", "");
        let e = format!("{:#}", CsvTable::read(&p).expect_err("empty"));
        assert!(e.contains("empty.csv"), "{e}");
        let p = write(d.path(), "dup.csv", "a,a\n1,2\n");
        let e = format!("{:#}", CsvTable::read(&p).expect_err("duplicate"));
        assert!(e.contains("dup.csv") && e.contains("twice"), "{e}");
    }

    #[test]
    fn empty_cells_are_nan_but_not_finite() {
        let d = tempfile::tempdir().expect("tempdir");
        let p = write(d.path(), "e.csv", "a\n\n");
        // The csv crate skips fully empty lines; a quoted empty cell is a row.
        let p2 = write(d.path(), "e2.csv", "a,b\n,1\n");
        let t = CsvTable::read(&p2).expect("reads");
        assert!(t.number(0, 0).expect("empty is NaN").is_nan());
        let e = t.finite(0, 0).expect_err("not finite").to_string();
        assert!(e.contains("e2.csv") && e.contains("line 2"), "{e}");
        assert!(CsvTable::read(&p).expect("reads").is_empty());
    }

    #[test]
    fn discover_orders_the_paper_controllers_first() {
        let d = tempfile::tempdir().expect("tempdir");
        for c in ["weights", "both", "none", "zeta", "estimation"] {
            std::fs::create_dir(d.path().join(c)).expect("mkdir");
            write(&d.path().join(c), "replay.csv", "t_s\n0\n");
        }
        std::fs::create_dir(d.path().join("empty")).expect("mkdir");
        let names: Vec<String> = discover(d.path())
            .expect("runs")
            .iter()
            .map(|p| p.file_name().expect("name").to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["none", "estimation", "weights", "both", "zeta"]);
        let e = discover(&d.path().join("missing"))
            .expect_err("missing")
            .to_string();
        assert!(e.contains("does not exist") && e.contains("missing"), "{e}");
        let e = discover(&d.path().join("empty"))
            .expect_err("empty")
            .to_string();
        assert!(e.contains("no replay.csv"), "{e}");
    }
}
