//! Sharding a sweep over many machines (a Slurm job array, a Kubernetes Indexed Job) and
//! joining the shards again.
//!
//! Shard `K/N` owns the points whose index `i` in the whole grid has `i % N == K - 1`: a
//! round-robin split, so that every shard gets a like mix of cheap and costly corners of the
//! grid. A shard writes its rows of `sweep.csv` (with their indices in the whole grid) and a
//! manifest, `shard.toml`. [`merge`] checks that the manifests belong to one sweep, that no
//! shard is missing or doubled and that every point is there once, then rebuilds the very
//! bytes an unsharded run writes: the rows are copied, and the Pareto fronts are computed from
//! the rows' numbers, which `sweep.csv` holds in shortest round-trip form.
use crate::robust::StudyRow;
use crate::sweep::{METRIC_COLUMNS, Objectives};
use serde::{Deserialize, Serialize};

/// One shard `K/N` of a grid, `1 <= K <= N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, from 1.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl Shard {
    /// The whole grid as one shard.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N`.
    pub fn parse(spec: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {spec:?}: expected K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether point `index` of the whole grid is this shard's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// `shard.toml`: what a shard was cut from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// What was sharded: `sweep` or `robust`.
    pub kind: String,
    /// `K/N`.
    pub shard: String,
    /// Points in the whole grid (samples in the whole study).
    pub points: usize,
    /// FNV-1a hash of the scenario text and every setting of the run (grid, `--set`s, seed,
    /// spreads), so that shards of different studies never merge.
    pub fingerprint: String,
}

/// The fingerprint of a study: FNV-1a (64 bit) over its inputs, each followed by a NUL.
pub fn fingerprint(scenario_text: &str, grid: &[String], sets: &[String]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let parts = std::iter::once(scenario_text)
        .chain(grid.iter().map(String::as_str))
        .chain(std::iter::once("--set"))
        .chain(sets.iter().map(String::as_str));
    for p in parts {
        for b in p.bytes().chain(std::iter::once(0)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// What [`merge`] rebuilds.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// `sweep.csv`, byte for byte as one unsharded run writes it.
    pub sweep_csv: String,
    /// The setting keys.
    pub keys: Vec<String>,
    /// Every point's objectives, in grid order, for the fronts.
    pub objectives: Vec<Objectives>,
}

/// Joins the rows of shards, each given as its folder's name (for errors), its `shard.toml`
/// and its CSV file: the header line and every row in index order, after checking that all
/// are of one `kind` and one study, that no shard is missing or doubled and no row is missing,
/// doubled or another shard's.
pub fn merge_rows<'a>(
    shards: &'a [(String, String, String)],
    file: &str,
) -> Result<(&'a str, Vec<&'a str>, String), String> {
    let first = shards.first().ok_or("no shard folders given")?;
    let mut header: Option<(&str, &str)> = None;
    let mut expect: Option<(String, usize, usize, String)> = None;
    let mut seen_k: Vec<Option<String>> = Vec::new();
    let mut rows: Vec<Option<&str>> = Vec::new();
    for (dir, manifest, csv) in shards {
        let m: Manifest =
            toml::from_str(manifest).map_err(|e| format!("{dir}/shard.toml: {}", e.message()))?;
        let s = Shard::parse(&m.shard).map_err(|e| format!("{dir}/shard.toml: {e}"))?;
        match &expect {
            None => {
                expect = Some((m.kind.clone(), s.n, m.points, m.fingerprint.clone()));
                seen_k = vec![None; s.n];
                rows = vec![None; m.points];
            }
            Some((kind, n, points, fp)) => {
                if (&m.kind, s.n, m.points, &m.fingerprint) != (kind, *n, *points, fp) {
                    return Err(format!(
                        "{dir} is {} shard {} of {} points with fingerprint {}, but {} is a \
                         {kind} shard of {n} shards, {points} points and fingerprint {fp}: \
                         not the same study",
                        m.kind, m.shard, m.points, m.fingerprint, first.0
                    ));
                }
            }
        }
        if let Some(other) = &seen_k[s.k - 1] {
            return Err(format!(
                "shard {} is given twice: {other} and {dir}",
                m.shard
            ));
        }
        seen_k[s.k - 1] = Some(dir.clone());
        let mut lines = csv.split_inclusive('\n');
        let h = lines.next().ok_or(format!("{dir}/{file} is empty"))?;
        match header {
            None => header = Some((h, dir)),
            Some((h0, d0)) if h0 != h => {
                return Err(format!(
                    "{dir}/{file} and {d0}/{file} differ in their columns"
                ));
            }
            Some(_) => {}
        }
        for line in lines {
            let i: usize = line
                .split(',')
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or(format!("{dir}/{file}: a row without an index: {line:?}"))?;
            if i >= rows.len() || !s.owns(i) {
                return Err(format!("{dir}/{file}: row {i} is not shard {}'s", m.shard));
            }
            if rows[i].replace(line).is_some() {
                return Err(format!("{dir}/{file}: row {i} appears twice"));
            }
        }
    }
    let missing: Vec<String> = seen_k
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_none())
        .map(|(k, _)| format!("{}/{}", k + 1, seen_k.len()))
        .collect();
    if !missing.is_empty() {
        return Err(format!("missing shard(s): {}", missing.join(", ")));
    }
    if let Some(i) = rows.iter().position(Option::is_none) {
        let n = seen_k.len();
        let k = i % n;
        let dir = seen_k[k].as_deref().unwrap_or("?");
        return Err(format!(
            "row {i} is in no shard's {file}: {dir}/{file} (shard {}/{n}) lacks it (a shard cut short?)",
            k + 1
        ));
    }
    let (header, _) = header.ok_or(format!("no {file}"))?;
    let kind = expect.map(|e| e.0).unwrap_or_default();
    Ok((header, rows.into_iter().flatten().collect(), kind))
}

/// The `kind` of a shard folder's `shard.toml`.
pub fn kind_of(manifest: &str) -> Result<String, String> {
    toml::from_str::<Manifest>(manifest)
        .map(|m| m.kind)
        .map_err(|e| format!("shard.toml: {}", e.message()))
}

/// Joins sweep shards (folder, `shard.toml`, `sweep.csv`).
pub fn merge(shards: &[(String, String, String)]) -> Result<Merged, String> {
    let (header, rows, kind) = merge_rows(shards, "sweep.csv")?;
    if kind != "sweep" {
        return Err(format!("these are {kind} shards, not sweep shards"));
    }
    let cols: Vec<&str> = header.trim_end().split(',').collect();
    let n_keys = cols.len().saturating_sub(METRIC_COLUMNS.len() + 2);
    let keys: Vec<String> = cols[1..1 + n_keys].iter().map(|s| s.to_string()).collect();
    let mut sweep_csv = header.to_string();
    let mut objectives = Vec::with_capacity(rows.len());
    for (i, line) in rows.into_iter().enumerate() {
        sweep_csv.push_str(line);
        objectives.push(
            Objectives::parse_row(&keys, line.trim_end_matches('\n'))
                .ok_or(format!("point {i}: a row that does not parse: {line:?}"))?,
        );
    }
    Ok(Merged {
        sweep_csv,
        keys,
        objectives,
    })
}

/// Joins Monte Carlo shards (folder, `shard.toml`, `samples.csv`): `samples.csv` as one
/// unsharded study writes it, and every sample's [`StudyRow`] for the summary.
pub fn merge_study(shards: &[(String, String, String)]) -> Result<(String, Vec<StudyRow>), String> {
    let (header, rows, kind) = merge_rows(shards, "samples.csv")?;
    if kind != "robust" {
        return Err(format!("these are {kind} shards, not robust shards"));
    }
    let mut csv = header.to_string();
    let mut out = Vec::with_capacity(rows.len());
    for (i, line) in rows.into_iter().enumerate() {
        csv.push_str(line);
        out.push(
            StudyRow::parse(line.trim_end_matches('\n'))
                .ok_or(format!("sample {i}: a row that does not parse: {line:?}"))?,
        );
    }
    Ok((csv, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_grid() {
        for n in 1..6 {
            for i in 0..40 {
                let owners = (1..=n).filter(|&k| Shard { k, n }.owns(i)).count();
                assert_eq!(owners, 1, "point {i} of {n} shards");
            }
        }
    }

    #[test]
    fn bad_shard_specs_are_refused() {
        for s in ["0/3", "4/3", "1/0", "a/b", "3", "1/2/3"] {
            assert!(Shard::parse(s).is_err(), "{s}");
        }
        assert_eq!(Shard::parse("3/3"), Ok(Shard { k: 3, n: 3 }));
    }
}
