//! What a sweep runs: the grids, the inputs that identify it, the episodes and the shards.
//!
//! **Episodes.** The grid's cells are `(i_mu, i_fm)`, `mu` major. Each cell holds `repeats`
//! instances; each instance runs every controller. Episode indices count
//! `(i_mu, i_fm, repeat, controller)` in that order, so episode `e` is the same episode in every
//! run of the same inputs.
//!
//! **Seeds.** Instance `n = cell * repeats + repeat` draws from ChaCha8 seeded with the sweep's
//! `seed`, on stream `n`: first the simulator's sensor-noise seed, then for every foot in spec
//! order two uniform numbers `u_mu, u_fm` in `[-1, 1]`; a foot other than the poor one gets
//! `mu (1 + perturb u_mu)`, `f_m (1 + perturb u_fm)` of the scenario's true values, rounded to
//! 1e-6 (so the CSV's printed inputs are exactly the values that ran). The controllers of one
//! instance therefore climb the same structure with the same noise, and nothing depends on the
//! order in which episodes run or on how they are split.
//!
//! **Shards.** Shard `I/N` (1-based) holds the episodes dealt to it by [`deal`]: a fixed
//! shuffle of the episode indices dealt round-robin, so the shards are disjoint, covering,
//! within one episode of the same size, and each gets a mix of controllers and cells (their
//! episodes take very different times).
//!
//! **Sweep id.** The FNV-1a 64 hash of the inputs' JSON, which holds the scenario's fingerprint
//! (the hash of the scenario file, its URDF and its scene, byte for byte). Shards carry it in
//! their header; the merge refuses shards of different sweeps.

use std::fmt;

use anyhow::Context;
use climb_control::ControllerMode;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::climb::scenario::{ContactSpec, Scenario};

/// Version of the episode CSV layout (in the inputs, so in the sweep id).
pub const FORMAT: u32 = 1;

/// Grid values and perturbed parameters are rounded to this many decimals (1e-6).
pub const INPUT_DECIMALS: usize = 6;

/// `x` rounded to [`INPUT_DECIMALS`] decimals.
#[must_use]
pub fn round_input(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// `n` evenly spaced values from `lo` to `hi` inclusive (rounded to 1e-6); `[lo]` for `n = 1`.
#[must_use]
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![round_input(lo)],
        _ => (0..n)
            .map(|i| round_input(lo + (hi - lo) * i as f64 / (n - 1) as f64))
            .collect(),
    }
}

/// Parses a grid: `LO:HI:N` (`N` evenly spaced values, both ends included) or a comma list
/// `A,B,C`. Values are rounded to 1e-6. Range checks are [`check_grid`]'s.
///
/// # Errors
/// A message for an empty grid, a non-number, or `N` that is not a count.
pub fn parse_grid(s: &str) -> Result<Vec<f64>, String> {
    let s = s.trim();
    if s.is_empty() {
        return Err("empty grid (expected LO:HI:N or a list A,B,C)".into());
    }
    let number = |t: &str| -> Result<f64, String> {
        let v: f64 = t
            .trim()
            .parse()
            .map_err(|_| format!("{:?} is not a number", t.trim()))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{v} is not a finite number"))
        }
    };
    let parts: Vec<&str> = s.split(':').collect();
    let values = match parts.as_slice() {
        [lo, hi, n] => {
            let n: usize = n
                .trim()
                .parse()
                .map_err(|_| format!("N = {:?} in LO:HI:N is not a count", n.trim()))?;
            if n == 0 {
                return Err(format!("{s}: empty grid (N = 0 values)"));
            }
            linspace(number(lo)?, number(hi)?, n)
        }
        [list] => list
            .split(',')
            .map(|t| {
                if t.trim().is_empty() {
                    Err(format!("{s}: empty value in the list"))
                } else {
                    number(t).map(round_input)
                }
            })
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err(format!("{s}: expected LO:HI:N or a list A,B,C")),
    };
    Ok(values)
}

/// Checks a parsed grid: not empty, strictly increasing, every value `>= min` (or `> min`
/// with `strict`). `what` names the flag and the quantity in the message.
///
/// # Errors
/// The first problem, naming the value.
pub fn check_grid(what: &str, values: &[f64], min: f64, strict: bool) -> Result<(), String> {
    if values.is_empty() {
        return Err(format!("{what}: empty grid"));
    }
    for &v in values {
        let ok = if strict { v > min } else { v >= min };
        if !ok {
            return Err(format!(
                "{what}: {v} is out of range (must be {} {min})",
                if strict { ">" } else { ">=" }
            ));
        }
    }
    for w in values.windows(2) {
        if w[1] <= w[0] {
            return Err(format!(
                "{what}: values must increase strictly ({} then {})",
                w[0], w[1]
            ));
        }
    }
    Ok(())
}

/// FNV-1a, 64 bits: the sweep id and the scenario fingerprint (not a cryptographic hash; it
/// tells sweeps apart, it does not authenticate them).
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The fingerprint of a scenario: FNV-1a 64 of its file, its URDF and its scene, in hex.
///
/// # Errors
/// A file that cannot be read.
pub fn scenario_fingerprint(sc: &Scenario) -> anyhow::Result<String> {
    let dir = sc.path.parent().unwrap_or(std::path::Path::new("."));
    let mut bytes = Vec::new();
    for p in [
        sc.path.clone(),
        dir.join(&sc.file.robot.urdf),
        dir.join(&sc.file.structure.scene),
    ] {
        let b = std::fs::read(&p).with_context(|| format!("reading {}", p.display()))?;
        bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&b);
    }
    Ok(format!("{:016x}", fnv1a64(&bytes)))
}

/// Everything that determines a sweep's episodes and results (the JSON of the shard header).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepInputs {
    /// CSV layout version ([`FORMAT`]).
    pub format: u32,
    /// Scenario name.
    pub scenario: String,
    /// [`scenario_fingerprint`] of the scenario.
    pub scenario_fingerprint: String,
    /// Structure label (`slope`, `hexagonal`, `overhang`).
    pub structure: String,
    /// Foot names, spec order.
    pub feet: Vec<String>,
    /// The scenario's true parameters per foot (spec order), before perturbation.
    pub true_contact: Vec<ContactSpec>,
    /// The poor foot, whose true parameters are the grid's.
    pub poor_foot: String,
    /// The poor foot's true `mu` values (increasing).
    pub mu: Vec<f64>,
    /// The poor foot's true `f_m` values, N (increasing).
    pub f_m: Vec<f64>,
    /// Controller modes, in the order of the episodes.
    pub controllers: Vec<String>,
    /// Steps per episode.
    pub steps: usize,
    /// Instances per cell.
    pub repeats: usize,
    /// Base seed.
    pub seed: u64,
    /// Relative perturbation of the other feet's true `mu` and `f_m` (uniform in `+-perturb`).
    pub perturb: f64,
}

/// One episode: one controller on one instance of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Index in the sweep (`0..n_episodes`).
    pub index: usize,
    /// Cell index `i_mu * n_fm + i_fm`.
    pub cell: usize,
    /// Index into the `mu` grid.
    pub i_mu: usize,
    /// Index into the `f_m` grid.
    pub i_fm: usize,
    /// Instance of the cell (`0..repeats`).
    pub repeat: usize,
    /// Controller.
    pub mode: ControllerMode,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// True parameters of every foot (spec order).
    pub true_contact: Vec<ContactSpec>,
}

impl SweepInputs {
    /// The inputs as one line of JSON (field order fixed by the struct).
    ///
    /// # Errors
    /// Never in practice (serialising plain data).
    pub fn to_json(&self) -> anyhow::Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// The sweep id: FNV-1a 64 of [`SweepInputs::to_json`], in hex.
    ///
    /// # Errors
    /// As [`SweepInputs::to_json`].
    pub fn id(&self) -> anyhow::Result<String> {
        Ok(format!("{:016x}", fnv1a64(self.to_json()?.as_bytes())))
    }

    /// Number of cells.
    #[must_use]
    pub fn n_cells(&self) -> usize {
        self.mu.len() * self.f_m.len()
    }

    /// Number of episodes.
    #[must_use]
    pub fn n_episodes(&self) -> usize {
        self.n_cells() * self.repeats * self.controllers.len()
    }

    /// The controller modes.
    ///
    /// # Errors
    /// An unknown mode name (a hand-edited header).
    pub fn modes(&self) -> anyhow::Result<Vec<ControllerMode>> {
        self.controllers
            .iter()
            .map(|c| {
                ControllerMode::from_name(c).with_context(|| format!("unknown controller {c:?}"))
            })
            .collect()
    }

    /// Every episode, in index order.
    ///
    /// # Errors
    /// An unknown poor foot or controller name.
    pub fn episodes(&self) -> anyhow::Result<Vec<Episode>> {
        let modes = self.modes()?;
        let poor = self
            .feet
            .iter()
            .position(|f| *f == self.poor_foot)
            .with_context(|| format!("poor foot {:?} is not a foot", self.poor_foot))?;
        let mut out = Vec::with_capacity(self.n_episodes());
        for (i_mu, &mu) in self.mu.iter().enumerate() {
            for (i_fm, &f_m) in self.f_m.iter().enumerate() {
                let cell = i_mu * self.f_m.len() + i_fm;
                for repeat in 0..self.repeats {
                    let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
                    rng.set_stream((cell * self.repeats + repeat) as u64);
                    let seed = rng.next_u64();
                    let mut true_contact = Vec::with_capacity(self.feet.len());
                    for (k, base) in self.true_contact.iter().enumerate() {
                        let u_mu: f64 = rng.random_range(-1.0..=1.0);
                        let u_fm: f64 = rng.random_range(-1.0..=1.0);
                        true_contact.push(if k == poor {
                            ContactSpec { mu, f_m }
                        } else {
                            ContactSpec {
                                mu: round_input((base.mu * (1.0 + self.perturb * u_mu)).max(1e-3)),
                                f_m: round_input((base.f_m * (1.0 + self.perturb * u_fm)).max(0.0)),
                            }
                        });
                    }
                    for &mode in &modes {
                        out.push(Episode {
                            index: out.len(),
                            cell,
                            i_mu,
                            i_fm,
                            repeat,
                            mode,
                            seed,
                            true_contact: true_contact.clone(),
                        });
                    }
                }
            }
        }
        Ok(out)
    }
}

/// A slice of a sweep: shard `index` of `count` (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    /// `1..=count`.
    pub index: usize,
    /// Number of shards, `>= 1`.
    pub count: usize,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parses `I/N` with `1 <= I <= N`.
    ///
    /// # Errors
    /// A message naming the problem (`3/2`: I is larger than N).
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("{s:?}: expected I/N (for example 2/8)"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("{s:?}: I = {:?} is not a positive integer", i.trim()))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("{s:?}: N = {:?} is not a positive integer", n.trim()))?;
        if count == 0 {
            return Err(format!("{s:?}: N must be at least 1"));
        }
        if index == 0 || index > count {
            return Err(format!(
                "{s:?}: I must be between 1 and N = {count} (shards are numbered from 1)"
            ));
        }
        Ok(Self { index, count })
    }

    /// The episodes of this shard out of a sweep of `n` (sorted): the episodes whose place in
    /// the fixed shuffle of `0..n` ([`deal`]) is `I - 1` modulo `N`.
    #[must_use]
    pub fn episodes(self, n: usize) -> Vec<usize> {
        deal(n, self.count)
            .into_iter()
            .enumerate()
            .filter(|&(_, s)| s == self.index - 1)
            .map(|(e, _)| e)
            .collect()
    }

    /// The shard's file name, `shard-I-of-N.csv`.
    #[must_use]
    pub fn file_name(self) -> String {
        format!("shard-{}-of-{}.csv", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The 0-based shard of each of `n` episodes split into `count` shards: episode `e` goes to
/// shard `pos(e) mod count`, where `pos` is a fixed pseudo-random permutation of `0..n`
/// (Fisher-Yates with ChaCha8 seeded with 0). Disjoint and covering, the shard sizes differ by
/// at most one, and unlike `e mod count` it does not alias with the grid's dimensions or the
/// controller cycle (with 5 controllers, `e mod 10` would give each shard a single
/// controller, and the controllers' episodes take very different times).
#[must_use]
pub fn deal(n: usize, count: usize) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..n).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        perm.swap(i, j);
    }
    let mut out = vec![0; n];
    for (pos, &e) in perm.iter().enumerate() {
        out[e] = pos % count.max(1);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> SweepInputs {
        SweepInputs {
            format: FORMAT,
            scenario: "s".into(),
            scenario_fingerprint: "0".into(),
            structure: "slope".into(),
            feet: vec!["AL".into(), "AR".into(), "BL".into(), "BR".into()],
            true_contact: vec![ContactSpec { mu: 0.5, f_m: 70.0 }; 4],
            poor_foot: "AR".into(),
            mu: vec![0.2, 0.4],
            f_m: vec![10.0, 30.0, 50.0],
            controllers: vec!["none".into(), "both".into()],
            steps: 2,
            repeats: 2,
            seed: 7,
            perturb: 0.1,
        }
    }

    #[test]
    fn grids_parse_and_check() {
        assert_eq!(parse_grid("0.15:0.6:10").unwrap().len(), 10);
        assert_eq!(
            parse_grid("5:70:3").unwrap(),
            vec![5.0, 37.5, 70.0],
            "both ends included"
        );
        assert_eq!(parse_grid("0.3").unwrap(), vec![0.3]);
        assert_eq!(parse_grid("0.1, 0.2").unwrap(), vec![0.1, 0.2]);
        for bad in [
            "",
            "0.1:0.2:0",
            "a,b",
            "0.1,,0.2",
            "1:2",
            "1:2:x",
            "1:inf:3",
        ] {
            assert!(parse_grid(bad).is_err(), "{bad:?} should not parse");
        }
        assert!(check_grid("--mu", &[0.1, 0.2], 0.0, true).is_ok());
        assert!(check_grid("--mu", &[-0.1, 0.2], 0.0, true).is_err());
        assert!(check_grid("--mu", &[0.0], 0.0, true).is_err());
        assert!(check_grid("--fm", &[0.0], 0.0, false).is_ok());
        assert!(check_grid("--mu", &[0.3, 0.2], 0.0, true).is_err());
        assert!(check_grid("--mu", &[], 0.0, true).is_err());
    }

    #[test]
    fn shards_partition_the_episodes_evenly_and_mix_the_controllers() {
        for n in [0, 1, 7, 47, 500] {
            for count in 1..12 {
                let mut seen = vec![0; n];
                let mut sizes = Vec::new();
                for index in 1..=count {
                    let mine = Shard { index, count }.episodes(n);
                    assert!(mine.windows(2).all(|w| w[0] < w[1]), "sorted");
                    for &e in &mine {
                        seen[e] += 1;
                    }
                    sizes.push(mine.len());
                }
                assert!(seen.iter().all(|&k| k == 1), "disjoint and covering");
                let (lo, hi) = (sizes.iter().min(), sizes.iter().max());
                assert!(hi.zip(lo).is_none_or(|(h, l)| h - l <= 1), "{sizes:?}");
            }
        }
        // The default sweep (500 episodes, 5 controllers) in 10 shards: every shard holds
        // every controller.
        for index in 1..=10 {
            let mine = Shard { index, count: 10 }.episodes(500);
            for c in 0..5 {
                assert!(
                    mine.iter().filter(|&&e| e % 5 == c).count() >= 3,
                    "shard {index}"
                );
            }
        }
        assert_eq!(deal(30, 4), deal(30, 4), "deterministic");
        assert_eq!(Shard::parse("2/8"), Ok(Shard { index: 2, count: 8 }));
        for bad in ["3/2", "0/2", "1/0", "x/2", "2", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn episodes_are_deterministic_and_share_instances_across_controllers() {
        let inp = inputs();
        let a = inp.episodes().unwrap();
        assert_eq!(a.len(), inp.n_episodes());
        assert_eq!(a, inp.episodes().unwrap());
        assert!(a.iter().enumerate().all(|(i, e)| e.index == i));
        for pair in a.chunks(2) {
            assert_eq!(pair[0].true_contact, pair[1].true_contact);
            assert_eq!(pair[0].seed, pair[1].seed);
            assert_ne!(pair[0].mode, pair[1].mode);
            // The poor foot carries the cell's values, the others stay within 10 %.
            assert_eq!(pair[0].true_contact[1].mu, inp.mu[pair[0].i_mu]);
            assert_eq!(pair[0].true_contact[1].f_m, inp.f_m[pair[0].i_fm]);
            for k in [0, 2, 3] {
                let c = pair[0].true_contact[k];
                assert!((c.mu - 0.5).abs() <= 0.05 + 1e-12 && (c.f_m - 70.0).abs() <= 7.0 + 1e-9);
            }
        }
        // Different instances differ.
        assert_ne!(a[0].true_contact, a[2].true_contact);
        let mut other = inp.clone();
        other.seed = 8;
        assert_ne!(inp.id().unwrap(), other.id().unwrap());
        assert_ne!(a[0].true_contact, other.episodes().unwrap()[0].true_contact);
    }
}
