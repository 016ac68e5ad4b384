//! The episode CSV of a sweep or of one shard, and the merge of shards.
//!
//! A file starts with four comment lines, then the CSV (header row, one row per episode in
//! episode order):
//! ```text
//! # slip-bench sweep episodes (layout: docs/sweep.md)
//! # sweep_id: 0123456789abcdef
//! # shard: 2/8            ("all" for a whole sweep)
//! # inputs: {"format":1,"scenario":"slope-unknown",...}
//! episode,cell,i_mu,...
//! ```
//! The sweep id is the hash of the inputs line ([`SweepInputs::id`]); a reader checks it, the
//! columns, and that the rows are exactly the shard's episodes (a truncated file is an error).
//! Files are written to a temporary name and renamed, so a shard killed while writing leaves no
//! file that looks complete.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use super::episode::columns;
use super::spec::{Shard, SweepInputs, fnv1a64};

/// First line of every episode CSV.
pub const MAGIC: &str = "# slip-bench sweep episodes (layout: docs/sweep.md)";

/// File name of a whole sweep's episodes.
pub const EPISODES_CSV: &str = "episodes.csv";

/// An episode CSV in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The sweep's inputs.
    pub inputs: SweepInputs,
    /// The inputs line as written (its hash is the id).
    pub inputs_json: String,
    /// The sweep id.
    pub id: String,
    /// The shard, `None` for a whole sweep.
    pub shard: Option<Shard>,
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, in episode order.
    pub rows: Vec<Vec<String>>,
}

fn episode_of(row: &[String]) -> anyhow::Result<usize> {
    row.first()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| anyhow!("a row without an episode number: {row:?}"))
}

impl Table {
    /// A table of `rows` (any order; sorted here by episode).
    ///
    /// # Errors
    /// A row without an episode number.
    pub fn new(
        inputs: SweepInputs,
        shard: Option<Shard>,
        mut rows: Vec<Vec<String>>,
    ) -> anyhow::Result<Self> {
        let inputs_json = inputs.to_json()?;
        let id = inputs.id()?;
        let mut keyed = rows
            .drain(..)
            .map(|r| Ok((episode_of(&r)?, r)))
            .collect::<anyhow::Result<Vec<_>>>()?;
        keyed.sort_by_key(|(e, _)| *e);
        Ok(Self {
            columns: columns(&inputs.feet),
            inputs,
            inputs_json,
            id,
            shard,
            rows: keyed.into_iter().map(|(_, r)| r).collect(),
        })
    }

    /// Index of column `name`.
    ///
    /// # Errors
    /// No such column.
    pub fn column(&self, name: &str) -> anyhow::Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| anyhow!("the episode CSV has no column {name:?}"))
    }

    /// The file's bytes.
    ///
    /// # Errors
    /// CSV encoding errors.
    pub fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = format!(
            "{MAGIC}\n# sweep_id: {}\n# shard: {}\n# inputs: {}\n",
            self.id,
            self.shard
                .map_or_else(|| "all".to_string(), |s| s.to_string()),
            self.inputs_json
        )
        .into_bytes();
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(&self.columns)?;
        for r in &self.rows {
            w.write_record(r)?;
        }
        out.extend(
            w.into_inner()
                .map_err(|e| anyhow!("encoding the CSV: {e}"))?,
        );
        Ok(out)
    }

    /// Writes the file (to a temporary name, then renamed).
    ///
    /// # Errors
    /// File system errors.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        write_atomic(path, &self.to_bytes()?)
    }

    /// Reads and checks a file.
    ///
    /// # Errors
    /// A message naming the file: not an episode CSV, a header whose id does not match its
    /// inputs, unknown columns, a row of another shard, missing rows.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the episode CSV", path.display()))?;
        Self::parse(&text).with_context(|| format!("{}", path.display()))
    }

    fn parse(text: &str) -> anyhow::Result<Self> {
        let mut lines = text.split_inclusive('\n');
        let mut header = BTreeMap::new();
        let mut offset = 0;
        match lines.next() {
            Some(l) if l.trim_end() == MAGIC => offset += l.len(),
            _ => bail!("not a sweep episode CSV (its first line is not {MAGIC:?})"),
        }
        for l in lines {
            let Some(rest) = l.strip_prefix("# ") else {
                break;
            };
            offset += l.len();
            let (k, v) = rest
                .split_once(": ")
                .ok_or_else(|| anyhow!("malformed header line {:?}", l.trim_end()))?;
            header.insert(k.to_string(), v.trim_end().to_string());
        }
        let get = |k: &str| {
            header
                .get(k)
                .cloned()
                .ok_or_else(|| anyhow!("the header has no `# {k}:` line"))
        };
        let id = get("sweep_id")?;
        let inputs_json = get("inputs")?;
        if format!("{:016x}", fnv1a64(inputs_json.as_bytes())) != id {
            bail!("the header's sweep_id {id} does not match its inputs line (edited file?)");
        }
        let inputs: SweepInputs =
            serde_json::from_str(&inputs_json).context("the header's inputs line")?;
        let shard = match get("shard")?.as_str() {
            "all" => None,
            s => Some(Shard::parse(s).map_err(|e| anyhow!("the header's shard: {e}"))?),
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(&text.as_bytes()[offset..]);
        let cols: Vec<String> = rdr.headers()?.iter().map(String::from).collect();
        let expected = columns(&inputs.feet);
        if cols != expected {
            bail!("its columns are not those of this version of slip-bench sweep");
        }
        let mut rows = Vec::new();
        for rec in rdr.records() {
            rows.push(rec?.iter().map(String::from).collect::<Vec<_>>());
        }
        let n = inputs.n_episodes();
        let this = shard.unwrap_or(Shard::ALL);
        let members = this.episodes(n);
        let mut last = None;
        for r in &rows {
            let e = episode_of(r)?;
            if members.binary_search(&e).is_err() {
                bail!("it holds episode {e}, which is not in shard {this} of {n} episodes");
            }
            if last.is_some_and(|l| e <= l) {
                bail!("its episodes are not in increasing order (episode {e})");
            }
            last = Some(e);
        }
        let want = members.len();
        if rows.len() != want {
            bail!(
                "it holds {} of the {want} episodes of shard {this} (truncated or still being written?)",
                rows.len()
            );
        }
        Ok(Self {
            inputs,
            inputs_json,
            id,
            shard,
            columns: cols,
            rows,
        })
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory.
///
/// # Errors
/// File system errors.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = path.with_extension("csv.partial");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))
}

/// The shard files named by the command line: a directory contributes its `shard-*.csv` files,
/// a file itself.
///
/// # Errors
/// A path that does not exist, or a directory without shard files.
pub fn shard_files(args: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .with_context(|| format!("reading the directory {}", a.display()))?
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".csv"))
                })
                .collect();
            if found.is_empty() {
                bail!(
                    "{}: no shard files (shard-I-of-N.csv) in this directory",
                    a.display()
                );
            }
            found.sort();
            out.extend(found);
        } else if a.is_file() {
            out.push(a.clone());
        } else {
            bail!("{}: no such file or directory", a.display());
        }
    }
    if out.is_empty() {
        bail!("no shard files given");
    }
    Ok(out)
}

/// The input fields in which two sweeps differ.
fn differing_inputs(a: &str, b: &str) -> Vec<String> {
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) = (
        serde_json::from_str::<serde_json::Value>(a),
        serde_json::from_str::<serde_json::Value>(b),
    ) else {
        return Vec::new();
    };
    a.keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .cloned()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect()
}

/// Reads the shard files and joins them into the whole sweep's table.
///
/// # Errors
/// A file that does not read ([`Table::read`]); shards of different sweeps (naming the input
/// fields that differ); shards of different shard counts; a shard given twice; missing shards
/// (naming them).
pub fn merge(files: &[PathBuf]) -> anyhow::Result<Table> {
    let mut tables = Vec::with_capacity(files.len());
    for f in files {
        tables.push((f.clone(), Table::read(f)?));
    }
    let Some((p0, t0)) = tables.first() else {
        bail!("no shard files given");
    };
    for (p, t) in &tables[1..] {
        if t.id != t0.id {
            let diff = differing_inputs(&t0.inputs_json, &t.inputs_json);
            bail!(
                "{} is from another sweep than {}: sweep_id {} vs {} (the inputs differ in: {})",
                p.display(),
                p0.display(),
                t.id,
                t0.id,
                if diff.is_empty() {
                    "?".to_string()
                } else {
                    diff.join(", ")
                }
            );
        }
    }
    let shard_of = |t: &Table| t.shard.unwrap_or(Shard::ALL);
    let count = shard_of(t0).count;
    for (p, t) in &tables {
        if shard_of(t).count != count {
            bail!(
                "{} is shard {} but {} is shard {}: shards of different splits cannot be merged",
                p.display(),
                shard_of(t),
                p0.display(),
                shard_of(t0)
            );
        }
    }
    let mut seen: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for (p, t) in &tables {
        let s = shard_of(t);
        if let Some(prev) = seen.insert(s.index, p) {
            bail!(
                "shard {s} is given twice: {} and {}",
                prev.display(),
                p.display()
            );
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "missing shard{} {} of sweep {} (found {}); run them with `slip-bench sweep ... --shard I/{count}`",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            t0.id,
            seen.keys()
                .map(|i| format!("{i}/{count}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let (inputs, inputs_json, id) = (t0.inputs.clone(), t0.inputs_json.clone(), t0.id.clone());
    let rows = tables.into_iter().flat_map(|(_, t)| t.rows).collect();
    let mut table = Table::new(inputs, None, rows)?;
    // Keep the header exactly as the shards wrote it.
    table.inputs_json = inputs_json;
    table.id = id;
    if table.rows.len() != table.inputs.n_episodes() {
        bail!(
            "the shards hold {} of the sweep's {} episodes",
            table.rows.len(),
            table.inputs.n_episodes()
        );
    }
    Ok(table)
}
