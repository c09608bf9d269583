//! `gaps.csv`: the gap histograms of every stage target, one row per bin (1 nm from 0 to 20 nm,
//! then 10 nm to 200 nm), with the pairs of the bin by the places of their closest points
//! (face–face, edge–face, edge–edge; [`crate::analysis::microfabric`]) in the exact gap and in
//! the potential's own gap. Overlapping pairs are in the first bin. `docs/outputs.md`
//! documents the columns.

use crate::analysis::microfabric::{bin_edges, Microfabric, BINS};
use crate::io::csv::{Cell, Column, TableWriter};

/// One bin of one target's histogram.
pub struct GapRow {
    /// stage index (from 0; written from 1)
    pub stage: usize,
    /// target stress (kPa)
    pub target: f64,
    /// bin index ([`bin_edges`])
    pub bin: usize,
    /// pairs in the bin of the exact gap: ff, ef, ee
    pub counts: [u64; 3],
    /// pairs in the bin of the potential's gap: ff, ef, ee
    pub model: [u64; 3],
}

impl GapRow {
    /// The rows of one target's histogram.
    pub fn rows(stage: usize, target: f64, m: &Microfabric) -> impl Iterator<Item = GapRow> + '_ {
        (0..BINS).map(move |bin| GapRow { stage, target, bin, counts: m.gaps[bin], model: m.gaps_model[bin] })
    }
}

/// µm to nm, rounded to 1e-9 nm so that the bin edges print as the round numbers they are.
fn nm(x: f64) -> f64 {
    (x * 1e12).round() / 1e9
}

/// The columns of `gaps.csv`, in order (public: scripts read them).
pub const COLUMNS: &[Column<GapRow>] = &[
    Column { name: "stage", unit: "", value: |r| Cell::U(r.stage as u64 + 1) },
    Column { name: "target_kpa", unit: "kPa", value: |r| Cell::F(r.target) },
    Column { name: "h_lo_nm", unit: "nm", value: |r| Cell::F(nm(bin_edges(r.bin).0)) },
    Column { name: "h_hi_nm", unit: "nm", value: |r| Cell::F(nm(bin_edges(r.bin).1)) },
    Column { name: "ff", unit: "", value: |r| Cell::U(r.counts[0]) },
    Column { name: "ef", unit: "", value: |r| Cell::U(r.counts[1]) },
    Column { name: "ee", unit: "", value: |r| Cell::U(r.counts[2]) },
    Column { name: "ff_model", unit: "", value: |r| Cell::U(r.model[0]) },
    Column { name: "ef_model", unit: "", value: |r| Cell::U(r.model[1]) },
    Column { name: "ee_model", unit: "", value: |r| Cell::U(r.model[2]) },
];

/// Appending writer of `gaps.csv`.
pub type GapsWriter = TableWriter<GapRow>;
