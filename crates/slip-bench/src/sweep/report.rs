//! The markdown summary of a sweep (`report.md`): the inputs, where each controller's success
//! boundary lies, `both` against `none` cell by cell, the success-rate tables, the maps.
//!
//! **Success boundary.** For a controller and an `f_m` row of the grid, the boundary is the
//! smallest `mu` from which the controller succeeds (success rate >= 0.5) at that `mu` and at
//! every larger `mu` of the row. Cells below the boundary that succeed anyway are listed as
//! exceptions (a non-monotone row).

use std::fmt::Write as _;

use super::maps::Maps;
use super::table::Table;

/// Success rate from which a cell counts as a success for the boundary.
pub const BOUNDARY_RATE: f64 = 0.5;

/// Where controller `k` succeeds in the `f_m` row `j`.
#[derive(Debug, Clone, PartialEq)]
pub enum Boundary {
    /// It succeeds at every `mu` of the row.
    Everywhere,
    /// It succeeds from `mu[i]` up (`i > 0`).
    From(usize),
    /// It fails at the largest `mu` of the row.
    Nowhere,
}

/// The boundary of controller `k` in row `j`, and the cells below it that succeed anyway.
#[must_use]
pub fn boundary(m: &Maps, k: usize, j: usize) -> (Boundary, Vec<usize>) {
    let ok = |i: usize| m.get(k, i, j).rate().is_some_and(|r| r >= BOUNDARY_RATE);
    let n = m.mu.len();
    let mut i = n;
    while i > 0 && ok(i - 1) {
        i -= 1;
    }
    let b = if i == 0 {
        Boundary::Everywhere
    } else if i == n {
        Boundary::Nowhere
    } else {
        Boundary::From(i)
    };
    let exceptions = (0..i).filter(|&x| ok(x)).collect();
    (b, exceptions)
}

/// Cells `(i_mu, i_fm)` where both `both` and `none` ran, split by how `both`'s success rate
/// compares with `none`'s: `(lower, equal, higher)`. `None` when either is not in the sweep.
#[must_use]
pub fn both_vs_none(m: &Maps) -> Option<[Vec<(usize, usize)>; 3]> {
    let (b, n) = (m.controller("both")?, m.controller("none")?);
    let mut out: [Vec<(usize, usize)>; 3] = Default::default();
    for i in 0..m.mu.len() {
        for j in 0..m.f_m.len() {
            if let (Some(rb), Some(rn)) = (m.get(b, i, j).rate(), m.get(n, i, j).rate()) {
                let slot = match rb.partial_cmp(&rn) {
                    Some(std::cmp::Ordering::Less) => 0,
                    Some(std::cmp::Ordering::Equal) => 1,
                    _ => 2,
                };
                out[slot].push((i, j));
            }
        }
    }
    Some(out)
}

/// The report's markdown. `maps_files` are the SVGs written beside it.
#[must_use]
pub fn markdown(t: &Table, m: &Maps, maps_files: &[std::path::PathBuf]) -> String {
    let inp = &t.inputs;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Robustness map: {} ({}), poor foot {}\n",
        inp.scenario, inp.structure, inp.poor_foot
    );
    let _ = writeln!(
        md,
        "Sweep `{}`: the true `mu` of {} over {} values ({} .. {}) and its true `f_m` over {} values \
         ({} .. {} N); the other feet's true values are the scenario's perturbed by up to {} % \
         (seeded, seed {}). {} instance{} per cell, each run by every controller ({}) for {} steps: \
         {} episodes. Success: every step completed, no contact loss, no fall. Method and files: \
         `docs/sweep.md`.\n",
        t.id,
        inp.poor_foot,
        inp.mu.len(),
        fmt_mu(inp.mu.first()),
        fmt_mu(inp.mu.last()),
        inp.f_m.len(),
        fmt_fm(inp.f_m.first()),
        fmt_fm(inp.f_m.last()),
        inp.perturb * 100.0,
        inp.seed,
        inp.repeats,
        if inp.repeats == 1 { "" } else { "s" },
        inp.controllers.join(", "),
        inp.steps,
        inp.n_episodes()
    );
    let errors: usize = m.cells.iter().flatten().map(|c| c.errors).sum();
    if errors > 0 {
        let _ = writeln!(
            md,
            "**{errors} episode(s) failed to run** (the `error` column of `episodes.csv`); they \
             count as failures.\n"
        );
    }
    let _ = writeln!(md, "## Success boundaries\n");
    let _ = writeln!(
        md,
        "The smallest true `mu` of {} from which the controller succeeds (success rate >= {}) \
         at that `mu` and every larger one, per `f_m` row; `all` = at every `mu` of the grid, \
         `never` = not even at the largest.\n",
        inp.poor_foot, BOUNDARY_RATE
    );
    let _ = write!(md, "| f_m (N) |");
    for c in &m.controllers {
        let _ = write!(md, " {c} |");
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|{}", " --- |".repeat(m.controllers.len() + 1));
    for j in (0..m.f_m.len()).rev() {
        let _ = write!(md, "| {:.1} |", m.f_m[j]);
        for k in 0..m.controllers.len() {
            let (b, ex) = boundary(m, k, j);
            let cell = match b {
                Boundary::Everywhere => "all".to_string(),
                Boundary::Nowhere => "never".to_string(),
                Boundary::From(i) => format!(">= {:.3}", m.mu[i]),
            };
            let ex = if ex.is_empty() {
                String::new()
            } else {
                format!(
                    " (also {})",
                    ex.iter()
                        .map(|&i| format!("{:.3}", m.mu[i]))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            let _ = write!(md, " {cell}{ex} |");
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md);
    for (k, c) in m.controllers.iter().enumerate() {
        let _ = writeln!(md, "- {}", boundary_sentence(m, k, c));
    }
    let _ = writeln!(md, "\n## `both` against `none`\n");
    match both_vs_none(m) {
        None => {
            let _ = writeln!(
                md,
                "Not applicable: the sweep does not run both `both` and `none`."
            );
        }
        Some([lower, equal, higher]) => {
            let total = lower.len() + equal.len() + higher.len();
            let _ = writeln!(
                md,
                "`both` >= `none` in {} of {total} cells ({} higher, {} equal); `both` < `none` in {} of {total} cells{}",
                equal.len() + higher.len(),
                higher.len(),
                equal.len(),
                lower.len(),
                if lower.is_empty() {
                    ".".to_string()
                } else {
                    format!(
                        ": {}.",
                        lower
                            .iter()
                            .map(|&(i, j)| format!("(mu {:.3}, f_m {:.1} N)", m.mu[i], m.f_m[j]))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            );
        }
    }
    let _ = writeln!(md, "\n## Success rates\n");
    for (k, c) in m.controllers.iter().enumerate() {
        let _ = writeln!(
            md,
            "### {c}\n\nRows: true `f_m` of {} (N); columns: its true `mu`. Cells: success rate / mean slip distance of {} (m; an episode that ends early at a contact loss or a fall has less time to slide, so read it beside the rate).\n",
            inp.poor_foot, inp.poor_foot
        );
        let _ = write!(md, "| f_m \\ mu |");
        for mu in &m.mu {
            let _ = write!(md, " {mu:.3} |");
        }
        let _ = writeln!(md);
        let _ = writeln!(md, "|{}", " --- |".repeat(m.mu.len() + 1));
        for j in (0..m.f_m.len()).rev() {
            let _ = write!(md, "| {:.1} |", m.f_m[j]);
            for i in 0..m.mu.len() {
                let s = m.get(k, i, j);
                let _ = write!(
                    md,
                    " {} / {} |",
                    s.rate().map_or("-".into(), |r| format!("{r:.2}")),
                    s.mean_slip().map_or("-".into(), |d| format!("{d:.3}"))
                );
            }
            let _ = writeln!(md);
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Maps\n");
    for f in maps_files {
        let name = f.display().to_string();
        let _ = writeln!(md, "![{name}]({name})\n");
    }
    let _ = writeln!(
        md,
        "Data: `episodes.csv` (one row per episode: every input and every field of `climb --json` \
         but the wall-clock ones), `cells.csv` (per controller and cell), `timing.csv` (wall time \
         per episode, machine-dependent)."
    );
    md
}

fn fmt_mu(x: Option<&f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

fn fmt_fm(x: Option<&f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.1}"))
}

/// One sentence on where controller `k` succeeds.
fn boundary_sentence(m: &Maps, k: usize, name: &str) -> String {
    let rows: Vec<(Boundary, Vec<usize>)> = (0..m.f_m.len()).map(|j| boundary(m, k, j)).collect();
    let cells_ok = (0..m.mu.len())
        .flat_map(|i| (0..m.f_m.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| m.get(k, i, j).rate().is_some_and(|r| r >= BOUNDARY_RATE))
        .count();
    let from: Vec<(usize, usize)> = rows
        .iter()
        .enumerate()
        .filter_map(|(j, (b, _))| match b {
            Boundary::From(i) => Some((j, *i)),
            _ => None,
        })
        .collect();
    let all = rows
        .iter()
        .filter(|(b, _)| *b == Boundary::Everywhere)
        .count();
    let never = rows.iter().filter(|(b, _)| *b == Boundary::Nowhere).count();
    let exceptions: usize = rows.iter().map(|(_, e)| e.len()).sum();
    let mut s = format!(
        "**{name}** succeeds in {cells_ok} of {} cells.",
        m.mu.len() * m.f_m.len()
    );
    if all == rows.len() {
        s.push_str(" No boundary inside the grid: it succeeds at every mu of every row.");
    } else if never == rows.len() {
        s.push_str(" It fails at the largest mu of every row: the boundary lies above the grid.");
    } else {
        if let (Some(lo), Some(hi)) = (
            from.iter().min_by_key(|(_, i)| *i),
            from.iter().max_by_key(|(_, i)| *i),
        ) {
            let _ = write!(
                s,
                " Its boundary runs from mu {:.3} (at f_m {:.1} N) to mu {:.3} (at f_m {:.1} N).",
                m.mu[lo.1], m.f_m[lo.0], m.mu[hi.1], m.f_m[hi.0]
            );
        }
        if all > 0 {
            let _ = write!(s, " It succeeds at every mu in {all} f_m row(s).");
        }
        if never > 0 {
            let _ = write!(s, " It fails even at the largest mu in {never} f_m row(s).");
        }
    }
    if exceptions > 0 {
        let _ = write!(
            s,
            " {exceptions} cell(s) below the boundary succeed anyway (non-monotone rows)."
        );
    }
    s
}
