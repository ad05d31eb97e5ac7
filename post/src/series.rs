//! A run's snapshots across its snapshot files, in time order.
//!
//! A run started at a write time (a restart) writes its own `postProcessing/snapshots/<startTime>/snapshots.h5`,
//! so a run chained across sittings has several files. [`Series`] opens them all and numbers their snapshots
//! as one sequence in time order: the files are ordered by their first snapshot's time (their start), and each
//! file's snapshots count up to the next file's start, from which the later file wins. So a restart's first
//! snapshot that repeats the previous file's last one is counted once, and a restart from an earlier write
//! time replaces what the earlier file wrote after that time.

use crate::error::{PostError, Result};
use sedibridge::io::snapshot::{Contacts, FluidMesh, FluidSnapshot, ParticleSnapshot, RunInfo, SnapshotReader};
use std::path::{Path, PathBuf};

/// Which snapshots of each file count: the files' snapshot times in the files' order, and the result is the
/// (file, snapshot) pairs in time order. A file's snapshot counts if it comes before the start (first time) of
/// the next file that starts later, by more than `tol` (s); files without snapshots count nothing. Times must
/// increase within a file, and two files may not start at the same time: the errors name the file by its
/// position, for the caller to name it in the error ([`PostError::at`]).
pub fn merge(times: &[Vec<f64>], tol: f64) -> std::result::Result<Vec<(usize, usize)>, (usize, PostError)> {
    let data = |message: String| PostError::Data { what: None, message };
    for (f, t) in times.iter().enumerate() {
        if let Some(w) = t.windows(2).position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)) {
            return Err((
                f,
                data(format!(
                    "snapshot times do not increase: snapshot {} at t = {} s, snapshot {} at t = {} s",
                    w,
                    t[w],
                    w + 1,
                    t[w + 1]
                )),
            ));
        }
    }
    let mut order: Vec<usize> = (0..times.len()).filter(|&f| !times[f].is_empty()).collect();
    order.sort_by(|&a, &b| times[a][0].total_cmp(&times[b][0]));
    let mut out = Vec::new();
    for (k, &f) in order.iter().enumerate() {
        let next_start = order.get(k + 1).map(|&g| times[g][0]);
        if let Some(s) = next_start {
            if (s - times[f][0]).abs() <= tol {
                return Err((
                    f,
                    data(format!("starts at t = {} s as another file does: which one counts is unclear", times[f][0])),
                ));
            }
        }
        let end = next_start.map_or(f64::INFINITY, |s| s - tol);
        out.extend(times[f].iter().enumerate().filter(|(_, &t)| t < end).map(|(i, _)| (f, i)));
    }
    Ok(out)
}

/// The snapshot files that `inputs` name: files as they are; a folder of a run (its
/// `postProcessing/snapshots/*/snapshots.h5`), of those start folders (`*/snapshots.h5`) or of one
/// (`snapshots.h5`); a pattern with `*`, `?` or `[` that names no file itself is expanded (quote it for the
/// shell to pass it on). Each file once. A folder or a pattern that names no file is an error of `FILES`.
pub fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = Vec::new();
    let mut push = |p: PathBuf| {
        if !out.iter().any(|q| same_file(q, &p)) {
            out.push(p);
        }
    };
    for input in inputs {
        let text = input.to_string_lossy();
        if input.is_dir() {
            let found = ["postProcessing/snapshots/*/snapshots.h5", "*/snapshots.h5", "snapshots.h5"]
                .iter()
                .map(|pattern| glob_files(&input.join(pattern).to_string_lossy()))
                .find(|f| !f.is_empty())
                .ok_or_else(|| PostError::Input {
                    option: "FILES".into(),
                    what: Some(input.display().to_string()),
                    message: "a folder without snapshot files (expected postProcessing/snapshots/<startTime>/snapshots.h5 in it)".into(),
                })?;
            found.into_iter().for_each(&mut push);
        } else if !input.exists() && text.contains(['*', '?', '[']) {
            let found = glob_files(&text);
            if found.is_empty() {
                return Err(PostError::Input {
                    option: "FILES".into(),
                    what: Some(text.into_owned()),
                    message: "no file matches".into(),
                });
            }
            found.into_iter().for_each(&mut push);
        } else {
            push(input.clone());
        }
    }
    Ok(out)
}

fn glob_files(pattern: &str) -> Vec<PathBuf> {
    glob::glob(pattern).map(|paths| paths.filter_map(|p| p.ok()).filter(|p| p.is_file()).collect()).unwrap_or_default()
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// One snapshot of the series: which file and which snapshot in it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    file: usize,
    index: usize,
}

/// The snapshots of one or more files of a run as one sequence in time order (see the module's doc).
pub struct Series {
    readers: Vec<SnapshotReader>,
    entries: Vec<Entry>,
    times: Vec<f64>,
    info: RunInfo,
    mesh: Option<FluidMesh>,
}

impl Series {
    /// Open the files that `inputs` name ([`expand`]). The files must describe the same run: the same box,
    /// gravity and (where they have one) fluid mesh.
    pub fn open(inputs: &[PathBuf]) -> Result<Self> {
        let files = expand(inputs)?;
        let readers = files.iter().map(|f| SnapshotReader::open(f)).collect::<sedibridge::error::Result<Vec<_>>>()?;
        let first = readers.first().ok_or_else(|| PostError::Input {
            option: "FILES".into(),
            what: None,
            message: "no snapshot file given".into(),
        })?;
        let info = first.info()?;
        let mut mesh: Option<(usize, FluidMesh)> = None;
        for (f, r) in readers.iter().enumerate() {
            let other = r.info()?;
            let scale = (0..3).map(|d| info.sim_box.hi[d] - info.sim_box.lo[d]).fold(0.0, f64::max);
            let close = |a: [f64; 3], b: [f64; 3], tol: f64| (0..3).all(|d| (a[d] - b[d]).abs() <= tol);
            if !(close(other.sim_box.lo, info.sim_box.lo, 1e-9 * scale)
                && close(other.sim_box.hi, info.sim_box.hi, 1e-9 * scale)
                && other.sim_box.periodic == info.sim_box.periodic
                && close(other.gravity, info.gravity, 0.0))
            {
                return Err(PostError::data(
                    format_args!("{} and {}", first.path().display(), r.path().display()),
                    format!(
                        "not the same run (box {:?} .. {:?}, gravity {:?} against box {:?} .. {:?}, gravity {:?})",
                        info.sim_box.lo,
                        info.sim_box.hi,
                        info.gravity,
                        other.sim_box.lo,
                        other.sim_box.hi,
                        other.gravity
                    ),
                ));
            }
            if let Some(m) = r.mesh()? {
                match &mesh {
                    None => mesh = Some((f, m)),
                    Some((g, known)) => {
                        let same = known.volume.len() == m.volume.len()
                            && known.centre.iter().zip(&m.centre).all(|(a, b)| close(*a, *b, 1e-9 * scale));
                        if !same {
                            return Err(PostError::data(
                                format_args!("{} and {}", readers[*g].path().display(), r.path().display()),
                                format!("different fluid meshes ({} and {} cells)", known.volume.len(), m.volume.len()),
                            ));
                        }
                    }
                }
            }
        }
        let times: Vec<Vec<f64>> = readers.iter().map(|r| r.times().to_vec()).collect();
        let smallest_gap = times
            .iter()
            .flat_map(|t| t.windows(2).map(|w| w[1] - w[0]))
            .filter(|g| *g > 0.0)
            .fold(f64::INFINITY, f64::min);
        let tol = if smallest_gap.is_finite() { 1e-3 * smallest_gap } else { 1e-12 };
        let pairs = merge(&times, tol).map_err(|(f, e)| e.at(readers[f].path().display()))?;
        let entries: Vec<Entry> = pairs.into_iter().map(|(file, index)| Entry { file, index }).collect();
        let times = entries.iter().map(|e| times[e.file][e.index]).collect();
        Ok(Series { readers, entries, times, info, mesh: mesh.map(|(_, m)| m) })
    }

    /// The snapshot times (s), in time order.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn info(&self) -> &RunInfo {
        &self.info
    }

    /// The fluid mesh, if any file has one.
    pub fn mesh(&self) -> Option<&FluidMesh> {
        self.mesh.as_ref()
    }

    /// The files, in the order given.
    pub fn files(&self) -> Vec<&Path> {
        self.readers.iter().map(|r| r.path()).collect()
    }

    /// How many snapshots of file `f` count, and how many it holds.
    pub fn counted(&self, f: usize) -> (usize, usize) {
        (self.entries.iter().filter(|e| e.file == f).count(), self.readers[f].times().len())
    }

    /// What snapshot `i` of the series is, for messages: "FILE snapshot K (t = T s)".
    pub fn name(&self, i: usize) -> String {
        let e = self.entries[i];
        format!("{} snapshot {} (t = {} s)", self.readers[e.file].path().display(), e.index, self.times[i])
    }

    /// A label of the whole series for table headers: its file, or the number of files.
    pub fn label(&self) -> String {
        match self.readers.as_slice() {
            [one] => one.path().display().to_string(),
            many => format!("{} snapshot files ({} ..)", many.len(), many[0].path().display()),
        }
    }

    fn at(&self, i: usize) -> Result<(&SnapshotReader, usize)> {
        let e = self.entries.get(i).ok_or_else(|| PostError::Input {
            option: "index".into(),
            what: None,
            message: format!(
                "snapshot {i} does not exist: the series has {} (0 .. {})",
                self.len(),
                self.len().saturating_sub(1)
            ),
        })?;
        Ok((&self.readers[e.file], e.index))
    }

    /// How many grains snapshot `i` holds.
    pub fn particle_count(&self, i: usize) -> Result<usize> {
        let (r, k) = self.at(i)?;
        Ok(r.particles(k)?.len())
    }

    /// The grains of snapshot `i`; an error if it has none.
    pub fn particles(&self, i: usize) -> Result<ParticleSnapshot> {
        let (r, k) = self.at(i)?;
        let p = r.particles(k)?;
        if p.is_empty() {
            return Err(PostError::data(self.name(i), "has no particles"));
        }
        Ok(p)
    }

    /// The contacts of snapshot `i`, if written then.
    pub fn contacts(&self, i: usize) -> Result<Option<Contacts>> {
        let (r, k) = self.at(i)?;
        Ok(r.contacts(k)?)
    }

    /// The fluid fields of snapshot `i`, if written then.
    pub fn fluid(&self, i: usize) -> Result<Option<FluidSnapshot>> {
        let (r, k) = self.at(i)?;
        match &self.mesh {
            Some(m) => Ok(r.fluid(k, m.volume.len())?),
            None => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restart_that_repeats_the_last_snapshot_counts_it_once() {
        // the first run writes 1..4, the restart from 4 writes 4 (again) .. 6
        let times = vec![vec![1.0, 2.0, 3.0, 4.0], vec![4.0 + 1e-12, 5.0, 6.0]];
        let m = merge(&times, 1e-3).unwrap();
        assert_eq!(m, vec![(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)]);
    }

    #[test]
    fn an_earlier_restart_replaces_what_followed_it_whatever_the_order_given() {
        // the first run went on to 6, a restart from 3 rewrote 3 .. 5: given in either order
        let times = vec![vec![3.0, 4.0, 5.0], vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], vec![]];
        let m = merge(&times, 1e-3).unwrap();
        assert_eq!(m, vec![(1, 0), (1, 1), (0, 0), (0, 1), (0, 2)]);
    }

    #[test]
    fn files_that_start_together_or_go_back_in_time_are_errors() {
        assert_eq!(merge(&[vec![1.0, 2.0], vec![1.0, 3.0]], 1e-3).unwrap_err().0, 0);
        let (f, e) = merge(&[vec![1.0, 2.0], vec![5.0, 4.0]], 1e-3).unwrap_err();
        let msg = e.at("b.h5").to_string();
        assert!(f == 1 && msg.starts_with("b.h5: snapshot times do not increase"), "{msg}");
    }
}
