//! `gaps.csv`: the gap histogram of every stage target, one row per 10 nm bin from 0 to 200 nm,
//! with the pairs of the bin by the places of their closest points (face–face, edge–face,
//! edge–edge; [`crate::analysis::microfabric`]). Overlapping pairs are in the first bin.
//! `docs/outputs.md` documents the columns.

use crate::analysis::microfabric::{Microfabric, BINS, H_BIN};
use crate::io::csv::{Cell, Column, TableWriter};

/// One bin of one target's histogram.
pub struct GapRow {
    /// stage index (from 0; written from 1)
    pub stage: usize,
    /// target stress (kPa)
    pub target: f64,
    /// bin index (0..20)
    pub bin: usize,
    /// pairs in the bin: ff, ef, ee
    pub counts: [u64; 3],
}

impl GapRow {
    /// The rows of one target's histogram.
    pub fn rows(stage: usize, target: f64, m: &Microfabric) -> impl Iterator<Item = GapRow> + '_ {
        (0..BINS).map(move |bin| GapRow { stage, target, bin, counts: m.gaps[bin] })
    }
}

/// The columns of `gaps.csv`, in order (public: scripts read them).
pub const COLUMNS: &[Column<GapRow>] = &[
    Column { name: "stage", unit: "", value: |r| Cell::U(r.stage as u64 + 1) },
    Column { name: "target_kpa", unit: "kPa", value: |r| Cell::F(r.target) },
    Column { name: "h_lo_nm", unit: "nm", value: |r| Cell::F(r.bin as f64 * H_BIN * 1e3) },
    Column { name: "h_hi_nm", unit: "nm", value: |r| Cell::F((r.bin + 1) as f64 * H_BIN * 1e3) },
    Column { name: "ff", unit: "", value: |r| Cell::U(r.counts[0]) },
    Column { name: "ef", unit: "", value: |r| Cell::U(r.counts[1]) },
    Column { name: "ee", unit: "", value: |r| Cell::U(r.counts[2]) },
];

/// Appending writer of `gaps.csv`.
pub type GapsWriter = TableWriter<GapRow>;
