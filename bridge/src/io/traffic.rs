//! The bridge's communication per rank and part of the step ([`crate::parallel::traffic`] says how each call is
//! counted), averaged per CFD step since the start of the run, with each rank's peak heap: written by rank 0 with
//! the timing, at the write times, to `postProcessing/traffic/<startTime>/traffic.dat`. The per-rank counters
//! reach rank 0 in one gather at those times only: nothing is added to a step.

use super::trajectory::create_table;
use crate::error::{BridgeError, Result};
use crate::parallel::traffic::{Counts, N_PARTS, PART_NAMES};
use bytemuck::{Pod, Zeroable};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// One rank's counters since the start of the run, as it sends them to rank 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RankTraffic {
    /// by part, in the order of [`PART_NAMES`]
    pub counts: [Counts; N_PARTS],
    /// the most bytes the bridge's heap has held on the rank (B)
    pub heap_peak: u64,
}

/// The columns of a rank's row after `time steps rank`: per part, what a CFD step averages.
const PER_PART: [&str; 4] = ["messages", "bytes_sent", "bytes_received", "collectives"];

/// The traffic file, written by rank 0.
pub struct TrafficWriter {
    out: BufWriter<File>,
    path: std::path::PathBuf,
}

impl TrafficWriter {
    pub fn create(case_dir: &Path, start_time: &str) -> Result<Self> {
        let columns: Vec<String> =
            PART_NAMES.iter().flat_map(|part| PER_PART.iter().map(move |c| format!("{part}_{c}"))).collect();
        let header = format!(
            "# sedibridge traffic: the bridge's own MPI communication (not LAMMPS's nor OpenFOAM's), per rank and part of \
             the step, averaged per CFD step since the start of the run (the counts over the CFD steps done, `steps`)\n\
             # per part: messages = point-to-point messages sent to other ranks (per step), bytes_sent and \
             bytes_received = bytes to and from other ranks (B per step), collectives = collective calls (per step); \
             writing = the snapshot, restart and particle-table gathers at their times (averaged over all steps); \
             other = the timing and heap reports and the start; heap_peak = the most the bridge's heap has held on \
             the rank (B). How each call counts: bridge/src/parallel/traffic.rs\n\
             # each write time: one row per rank, then a row `max` with the largest of each column over the ranks\n\
             # time steps rank {} heap_peak",
            columns.join(" ")
        );
        let (path, out) = create_table(case_dir, "traffic", start_time, "traffic.dat", &header)?;
        Ok(TrafficWriter { out, path })
    }

    /// The rows at simulated time `time` after `steps` CFD steps: every rank's, by rank, then their maximum.
    pub fn write(&mut self, time: f64, steps: u64, ranks: &[RankTraffic]) -> Result<()> {
        let rows: Vec<Vec<f64>> = ranks.iter().map(|r| per_step(r, steps)).collect();
        let max: Vec<f64> = (0..rows.first().map_or(0, Vec::len))
            .map(|c| rows.iter().map(|r| r[c]).fold(f64::NEG_INFINITY, f64::max))
            .collect();
        let line = |rank: &str, row: &[f64]| {
            let (counts, heap) = row.split_at(row.len() - 1);
            let cols: Vec<String> = counts.iter().map(|v| format!("{v:.3}")).collect();
            format!("{time:e} {steps} {rank} {} {}", cols.join(" "), heap[0])
        };
        let mut text: String = rows.iter().enumerate().map(|(r, row)| line(&r.to_string(), row) + "\n").collect();
        text += &(line("max", &max) + "\n");
        self.out
            .write_all(text.as_bytes())
            .and_then(|_| self.out.flush())
            .map_err(BridgeError::io(format!("write {}", self.path.display())))
    }
}

/// A rank's counts per CFD step, part after part, and its peak heap.
fn per_step(r: &RankTraffic, steps: u64) -> Vec<f64> {
    let n = steps.max(1) as f64;
    let mut row: Vec<f64> = r
        .counts
        .iter()
        .flat_map(|c| [c.messages, c.bytes_sent, c.bytes_received, c.collectives])
        .map(|v| v as f64 / n)
        .collect();
    row.push(r.heap_peak as f64);
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two ranks' rows and their maximum, averaged over the steps, under a header naming every column.
    #[test]
    fn rows_per_rank_then_the_maximum() {
        let dir = std::env::temp_dir().join(format!("sedi-traffic-{}", std::process::id()));
        let mut out = TrafficWriter::create(&dir, "0").unwrap();
        let mut a = RankTraffic { heap_peak: 1000, ..Default::default() };
        a.counts[0] = Counts { messages: 4, bytes_sent: 800, bytes_received: 400, collectives: 6 };
        let mut b = RankTraffic { heap_peak: 3000, ..Default::default() };
        b.counts[0] = Counts { messages: 2, bytes_sent: 1000, bytes_received: 0, collectives: 6 };
        b.counts[5].bytes_sent = 5;
        out.write(0.0002, 2, &[a, b]).unwrap();
        let text = std::fs::read_to_string(dir.join("postProcessing/traffic/0/traffic.dat")).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let names: Vec<&str> = lines[3].trim_start_matches("# ").split(' ').collect();
        assert_eq!(names.len(), 3 + 4 * N_PARTS + 1);
        assert_eq!(&names[..5], ["time", "steps", "rank", "routing_messages", "routing_bytes_sent"]);
        assert_eq!(names[3 + 4 * 5 + 1], "writing_bytes_sent");
        let rows: Vec<Vec<&str>> = lines[4..].iter().map(|l| l.split(' ').collect()).collect();
        assert_eq!(rows.len(), 3);
        assert!(rows.iter().all(|r| r.len() == names.len()));
        assert_eq!(&rows[0][..7], ["2e-4", "2", "0", "2.000", "400.000", "200.000", "3.000"]);
        assert_eq!(&rows[1][..7], ["2e-4", "2", "1", "1.000", "500.000", "0.000", "3.000"]);
        assert_eq!(&rows[2][..7], ["2e-4", "2", "max", "2.000", "500.000", "200.000", "3.000"]);
        assert_eq!((rows[1][3 + 4 * 5 + 1], rows[2][3 + 4 * 5 + 1]), ("2.500", "2.500"));
        assert_eq!((rows[0].last(), rows[2].last()), (Some(&"1000"), Some(&"3000")));
    }
}
