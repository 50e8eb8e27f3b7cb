//! The decoded contents of a snapshot: a borrowing view of the payload, no copies.

use serde::{Deserialize, Serialize};

/// A little-endian `f32` array borrowed from the snapshot bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct F32s<'a>(#[serde(borrow)] pub &'a [u8]);

/// A little-endian `u32` array borrowed from the snapshot bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct U32s<'a>(#[serde(borrow)] pub &'a [u8]);

macro_rules! le_array {
    ($name:ident, $t:ty) => {
        impl<'a> $name<'a> {
            /// Number of values (a trailing partial value is not counted; see `is_whole`).
            pub fn len(&self) -> usize {
                self.0.len() / 4
            }
            /// Whether there are no values.
            pub fn is_empty(&self) -> bool {
                self.0.len() < 4
            }
            /// Whether the byte length is a whole number of values.
            pub fn is_whole(&self) -> bool {
                self.0.len().is_multiple_of(4)
            }
            /// The `i`-th value, if present.
            #[inline]
            pub fn get(&self, i: usize) -> Option<$t> {
                let start = i.checked_mul(4)?;
                let b = self.0.get(start..start.checked_add(4)?)?;
                Some(<$t>::from_le_bytes([b[0], b[1], b[2], b[3]]))
            }
            /// All values in order.
            pub fn iter(&self) -> impl Iterator<Item = $t> + 'a {
                self.0
                    .chunks_exact(4)
                    .map(|b| <$t>::from_le_bytes([b[0], b[1], b[2], b[3]]))
            }
        }
    };
}

le_array!(F32s, f32);
le_array!(U32s, u32);

/// The spatial index: a grid over the state space (see [`crate::grid`]) and the table of
/// where each cell's support points start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Index<'a> {
    /// Lower edge of the grid per state dim (`S` values; `-pi` for an angle).
    #[serde(borrow)]
    pub origin: F32s<'a>,
    /// Cell width per state dim (`S` values).
    #[serde(borrow)]
    pub width: F32s<'a>,
    /// Cells per state dim (`S` values; their product is the number of cells `C`).
    #[serde(borrow)]
    pub count: U32s<'a>,
    /// `C + 1` offsets: the points of cell `c` are `cell_start[c] .. cell_start[c + 1]`.
    #[serde(borrow)]
    pub cell_start: U32s<'a>,
}

/// Where a snapshot comes from: free text for people, bounded in length.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity<'a> {
    /// The program that wrote it, e.g. `lawer 0.1.0`.
    #[serde(borrow)]
    pub trainer: &'a str,
    /// The settings that produced it (`key=value` pairs separated by spaces).
    #[serde(borrow)]
    pub settings: &'a str,
}

/// The catch ([`crate::catch::CatchLaw`]): a box around a set point and the affine feedback
/// that replaces eq. 15's mean inside it. It travels after the [`Payload`] in the same body,
/// announced by [`super::FLAG_CATCH`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CatchSection<'a> {
    /// The set point `c` (`S` values).
    #[serde(borrow)]
    pub centre: F32s<'a>,
    /// The box's half widths `r` (`S` positive values).
    #[serde(borrow)]
    pub radius: F32s<'a>,
    /// The gain `K`, row-major, one row of `S` values per action component (`A S` values).
    #[serde(borrow)]
    pub gain: F32s<'a>,
    /// The action `b` at the set point (`A` values).
    #[serde(borrow)]
    pub offset: F32s<'a>,
    /// Whether the feedback acts only where it is within the action bounds: not part of
    /// the postcard value but the header's [`super::FLAG_CATCH_UNSATURATED`].
    #[serde(skip)]
    pub unsaturated: bool,
}

/// The decoded contents of a snapshot (format version 2). Arrays are plain little-endian
/// arrays, never nalgebra types; the support points are records sorted by cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Payload<'a> {
    /// The task code ([`crate::TaskId::code`]).
    pub task: u8,
    /// State dimensions `S`.
    pub state_dim: u8,
    /// Action dimensions `A`.
    pub action_dim: u8,
    /// Bit `k` set: state component `k` is an angle.
    pub angle_mask: u16,
    /// The ridge `kappa` of the mean regression.
    pub ridge: f32,
    /// `alpha_0` of eq. 15.
    pub alpha0: f32,
    /// The kernel cut-off: support points farther than `d^2 = (s_j - s)^T D (s_j - s)` from
    /// the query do not count (the runtime's indexed evaluation).
    pub cutoff: f32,
    /// The diagonal of the state kernel matrix `D` (`S` values).
    #[serde(borrow)]
    pub bandwidth: F32s<'a>,
    /// Lower action bounds (`A` values).
    #[serde(borrow)]
    pub action_low: F32s<'a>,
    /// Upper action bounds (`A` values).
    #[serde(borrow)]
    pub action_high: F32s<'a>,
    /// `sigma_init` per action component (`A` values).
    #[serde(borrow)]
    pub sigma_init: F32s<'a>,
    /// The spatial index over the support states.
    #[serde(borrow)]
    pub index: Index<'a>,
    /// `M` records of `S + 1 + 2 A` values, in cell order: the state `s_j`, `ln u_j`, the
    /// action `a_j` and the squared residuals `(a_j - mu(s_j))^2`.
    #[serde(borrow)]
    pub points: F32s<'a>,
    /// Where the snapshot comes from.
    #[serde(borrow)]
    pub identity: Identity<'a>,
    /// The catch, if the snapshot has one: not part of the postcard `Payload` value but the
    /// value after it ([`super::FLAG_CATCH`]).
    #[serde(skip)]
    pub catch: Option<CatchSection<'a>>,
}

impl Payload<'_> {
    /// Values per support point record: `S + 1 + 2 A`.
    pub fn record_len(&self) -> usize {
        self.state_dim as usize + 1 + 2 * self.action_dim as usize
    }

    /// The number of support points `M`.
    pub fn support_len(&self) -> usize {
        self.points.len() / self.record_len()
    }
}
