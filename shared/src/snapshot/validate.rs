//! Structural validation of a decoded payload: after [`validate`] every read the policy makes
//! is in bounds and every point is where the index says it is.

use super::CatchSection;
use super::{F32s, Payload, SnapshotError, MAX_DIM};
use crate::grid::{Grid, MAX_CELLS};

/// The longest identity string (each of trainer and settings), in bytes.
pub const MAX_IDENTITY_LEN: usize = 1024;

fn check_len(field: &'static str, a: &F32s<'_>, expected: usize) -> Result<(), SnapshotError> {
    if !a.is_whole() || a.len() != expected {
        return Err(SnapshotError::BadArrayLength {
            field,
            expected,
            found: a.0.len() / 4,
        });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(SnapshotError::NonFinite { field });
    }
    Ok(())
}

fn positive(field: &'static str, x: f32) -> Result<(), SnapshotError> {
    if !x.is_finite() {
        return Err(SnapshotError::NonFinite { field });
    }
    if x <= 0.0 {
        return Err(SnapshotError::NonPositive { field });
    }
    Ok(())
}

/// The shape fields every payload kind has, checked: a known task, dims in `1..=MAX_DIM`
/// (a built-in task's own), an angle mask within the state dims. Returns `(S, A)`.
pub(crate) fn check_shape(
    task: u8,
    state_dim: u8,
    action_dim: u8,
    angle_mask: u16,
) -> Result<(usize, usize), SnapshotError> {
    let task = crate::TaskId::from_code(task).ok_or(SnapshotError::UnknownTask(task))?;
    let (s, a) = (state_dim as usize, action_dim as usize);
    for (field, value) in [("state_dim", s), ("action_dim", a)] {
        if value == 0 || value > MAX_DIM {
            return Err(SnapshotError::BadDimension { field, value });
        }
    }
    // A built-in task has fixed dims; only a custom task's dims come from the snapshot.
    if let Some((ts, ta)) = task.dims() {
        for (field, value, wanted) in [("state_dim", s, ts), ("action_dim", a, ta)] {
            if value != wanted {
                return Err(SnapshotError::BadDimension { field, value });
            }
        }
    }
    // `s` may be 16, the width of the mask: shift in 32 bits.
    if u32::from(angle_mask) >> s != 0 {
        return Err(SnapshotError::BadDimension {
            field: "angle_mask",
            value: angle_mask as usize,
        });
    }
    Ok((s, a))
}

/// Checks everything the format promises about `p` (see the module docs of
/// [`crate::snapshot`] for the list).
pub(super) fn validate(p: &Payload<'_>) -> Result<(), SnapshotError> {
    let (s, a) = check_shape(p.task, p.state_dim, p.action_dim, p.angle_mask)?;
    let record = p.record_len();
    if !p.points.is_whole() || !p.points.len().is_multiple_of(record) {
        let found = p.points.0.len() / 4;
        return Err(SnapshotError::BadArrayLength {
            field: "points",
            expected: found - found % record,
            found,
        });
    }
    let m = p.support_len();
    check_len("bandwidth", &p.bandwidth, s)?;
    check_len("action_low", &p.action_low, a)?;
    check_len("action_high", &p.action_high, a)?;
    check_len("sigma_init", &p.sigma_init, a)?;
    check_len("points", &p.points, m * record)?;
    for (field, x) in [
        ("ridge", p.ridge),
        ("alpha0", p.alpha0),
        ("cutoff", p.cutoff),
    ] {
        positive(field, x)?;
    }
    for x in p.bandwidth.iter() {
        positive("bandwidth", x)?;
    }
    for x in p.sigma_init.iter() {
        positive("sigma_init", x)?;
    }
    let residual_negative = (0..m).any(|j| {
        (0..a).any(|k| {
            p.points
                .get(j * record + s + 1 + a + k)
                .is_some_and(|r| r < 0.0)
        })
    });
    if residual_negative {
        return Err(SnapshotError::NonPositive { field: "residuals" });
    }
    if p.action_low
        .iter()
        .zip(p.action_high.iter())
        .any(|(lo, hi)| lo > hi)
    {
        return Err(SnapshotError::InvalidBounds);
    }
    if p.identity.trainer.len() > MAX_IDENTITY_LEN || p.identity.settings.len() > MAX_IDENTITY_LEN {
        return Err(SnapshotError::IdentityTooLong);
    }
    if let Some(c) = &p.catch {
        validate_catch(c, s, a)?;
    }
    validate_index(p, &padded_grid(p)?)
}

/// The catch of an `S`-state, `A`-action policy, checked (either payload kind): lengths,
/// every value finite, every half width positive.
pub(crate) fn validate_catch(
    c: &CatchSection<'_>,
    s: usize,
    a: usize,
) -> Result<(), SnapshotError> {
    check_len("catch centre", &c.centre, s)?;
    check_len("catch radius", &c.radius, s)?;
    check_len("catch gain", &c.gain, a * s)?;
    check_len("catch offset", &c.offset, a)?;
    for x in c.radius.iter() {
        positive("catch radius", x)?;
    }
    Ok(())
}

/// The payload's grid padded to [`MAX_DIM`] dims (one cell each beyond `S`), so one
/// dim-independent function checks every shape.
fn padded_grid(p: &Payload<'_>) -> Result<Grid<MAX_DIM>, SnapshotError> {
    let s = p.state_dim as usize;
    let ix = &p.index;
    check_len("index origin", &ix.origin, s)?;
    check_len("index width", &ix.width, s)?;
    if !ix.count.is_whole() || ix.count.len() != s {
        return Err(SnapshotError::BadArrayLength {
            field: "index count",
            expected: s,
            found: ix.count.0.len() / 4,
        });
    }
    let mut g = Grid {
        origin: [0.0; MAX_DIM],
        width: [1.0; MAX_DIM],
        count: [1; MAX_DIM],
        angle: [false; MAX_DIM],
    };
    for k in 0..s {
        let (o, w, c) = (
            ix.origin.get(k).unwrap_or(f32::NAN),
            ix.width.get(k).unwrap_or(f32::NAN),
            ix.count.get(k).unwrap_or(0),
        );
        if w.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(SnapshotError::BadGrid { field: "width" });
        }
        if c == 0 || c as usize > MAX_CELLS {
            return Err(SnapshotError::BadGrid { field: "count" });
        }
        let angle = (p.angle_mask >> k) & 1 == 1;
        // An angle grid is exactly the writer's: origin -pi and whole cells 2 pi / count wide.
        // The index wraps positions by `count` cells, so any other lap (a tolerance of 1e-3
        // was once allowed) lets the near search miss points within the cut-off.
        if angle {
            let pi = core::f32::consts::PI;
            if o != -pi || w != 2.0 * pi / c as f32 {
                return Err(SnapshotError::BadGrid {
                    field: "angle cells",
                });
            }
        }
        g.origin[k] = o;
        g.width[k] = w;
        g.count[k] = c;
        g.angle[k] = angle;
    }
    if g.cells() > MAX_CELLS {
        return Err(SnapshotError::BadGrid { field: "count" });
    }
    Ok(g)
}

/// The cell table runs from 0 to `M` without decreasing, and every point lies in its cell.
fn validate_index(p: &Payload<'_>, g: &Grid<MAX_DIM>) -> Result<(), SnapshotError> {
    let (s, record, m) = (p.state_dim as usize, p.record_len(), p.support_len());
    let cells = g.cells();
    let table = &p.index.cell_start;
    if !table.is_whole() || table.len() != cells + 1 {
        return Err(SnapshotError::BadArrayLength {
            field: "index cell_start",
            expected: cells + 1,
            found: table.0.len() / 4,
        });
    }
    if table.get(0) != Some(0) || table.get(cells).map(|x| x as usize) != Some(m) {
        return Err(SnapshotError::CellTableBounds);
    }
    let pairs = || table.iter().zip(table.iter().skip(1)).enumerate();
    if let Some((cell, _)) = pairs().find(|(_, (start, end))| end < start) {
        return Err(SnapshotError::CellTableUnordered { cell });
    }
    let mut point = 0usize;
    for (cell, (start, end)) in pairs() {
        for j in start as usize..end as usize {
            let mut state = [0.0f32; MAX_DIM];
            for (k, x) in state.iter_mut().take(s).enumerate() {
                *x = p.points.get(j * record + k).unwrap_or(f32::NAN);
                // The evaluation's inner loop wraps a difference of two angles once
                // (`angle::wrap_near`): it needs every stored angle within [-pi, pi].
                let pi = core::f32::consts::PI;
                if g.angle[k] && !(-pi..=pi).contains(x) {
                    return Err(SnapshotError::AngleOutOfRange { point, dim: k });
                }
            }
            if g.cell_of(&state) != Some(cell) {
                return Err(SnapshotError::PointInWrongCell { point });
            }
            point += 1;
        }
    }
    Ok(())
}
