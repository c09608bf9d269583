//! The contact trace of one particle (`[output.trace]`, e.g. `slide.csv`): its displacement
//! from the start and its frictional contact, one row per `every` steps. Columns declared once
//! in [`COLUMNS`].

use crate::interaction::friction::TraceRecord;
use crate::io::csv::{Cell, Column, TableWriter};
use crate::math::DVec3;

/// What a trace row is made from.
pub struct TracePoint {
    /// time (µs)
    pub time: f64,
    /// displacement of the traced particle from its start (unwrapped, µm)
    pub disp: DVec3,
    /// its frictional contact in the last force evaluation (zero when none)
    pub contact: TraceRecord,
}

/// The columns of the trace file, in order.
pub const COLUMNS: &[Column<TracePoint>] = &[
    Column { name: "time", unit: "µs", value: |p| Cell::F(p.time) },
    Column { name: "disp_x", unit: "µm", value: |p| Cell::F(p.disp.x) },
    Column { name: "disp_y", unit: "µm", value: |p| Cell::F(p.disp.y) },
    Column { name: "fn", unit: "1e-9 N", value: |p| Cell::F(p.contact.f_n) },
    Column { name: "mu_fn", unit: "1e-9 N", value: |p| Cell::F(p.contact.mu_f_n) },
    Column { name: "ft_x", unit: "1e-9 N", value: |p| Cell::F(p.contact.f_t.x) },
    Column { name: "ft_y", unit: "1e-9 N", value: |p| Cell::F(p.contact.f_t.y) },
    Column { name: "ft_z", unit: "1e-9 N", value: |p| Cell::F(p.contact.f_t.z) },
    Column { name: "ft", unit: "1e-9 N", value: |p| Cell::F(p.contact.f_t.length()) },
    Column { name: "sliding", unit: "", value: |p| Cell::U(u64::from(p.contact.sliding)) },
];

/// Appending writer of the trace file: `TraceWriter::open(path, COLUMNS)`.
pub type TraceWriter = TableWriter<TracePoint>;
