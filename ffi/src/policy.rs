//! The policy loaded storage holds: one enum over every supported shape (1 to 6 state dims,
//! 1 to 3 action dims), each `f32` or fixed point, decoded from a checked snapshot frame.

use crate::codes::{snapshot_code, E_SHAPE, E_STATE, E_UNSUPPORTED_SHAPE};
use lawer_runtime::{Policy, QuantizedPolicy};
use lawer_shared::snapshot;

macro_rules! shapes {
    ($($variant:ident = ($s:literal, $a:literal)),* $(,)?) => {
        /// A loaded policy of any supported shape, f32 or fixed point.
        pub(crate) enum AnyPolicy {
            $($variant(Kind<Policy<'static, $s, $a>, QuantizedPolicy<'static, $s, $a>>),)*
        }

        impl AnyPolicy {
            /// Decodes a checked (and, if asked, verified) `frame` as a policy of `s` x `a` dims.
            pub(crate) fn load(frame: snapshot::Frame<'static>, s: usize, a: usize) -> Result<Self, i32> {
                match (s, a, frame.quantized) {
                    $(($s, $a, false) => Policy::<$s, $a>::from_frame(frame)
                        .map(|p| AnyPolicy::$variant(Kind::F32(p)))
                        .map_err(snapshot_code),
                    ($s, $a, true) => QuantizedPolicy::<$s, $a>::from_frame(frame)
                        .map(|p| AnyPolicy::$variant(Kind::Fixed(p)))
                        .map_err(snapshot_code),)*
                    // A shape without code here: the snapshot's own errors come first.
                    (_, _, quantized) => {
                        if quantized {
                            lawer_shared::quant::decode(frame.payload).map_err(snapshot_code)?;
                        } else {
                            snapshot::decode_frame(&frame).map_err(snapshot_code)?;
                        }
                        Err(E_UNSUPPORTED_SHAPE)
                    }
                }
            }

            /// `(state dims, action dims)`.
            pub(crate) fn shape(&self) -> (usize, usize) {
                match self {
                    $(AnyPolicy::$variant(_) => ($s, $a),)*
                }
            }

            /// Evaluates at `state`, writes mean and std; returns the kernel weight.
            pub(crate) fn evaluate(&self, state: &[f32], mean: &mut [f32], std: Option<&mut [f32]>) -> Result<f32, i32> {
                match self {
                    $(AnyPolicy::$variant(p) => {
                        let s: [f32; $s] = state.try_into().map_err(|_| E_SHAPE)?;
                        let out = match p {
                            Kind::F32(p) => p.evaluate(&s),
                            Kind::Fixed(p) => p.evaluate(&s),
                        }
                        .map_err(|_| E_STATE)?;
                        mean.iter_mut().zip(out.mean).for_each(|(m, v)| *m = v);
                        if let Some(std) = std {
                            std.iter_mut().zip(out.std).for_each(|(m, v)| *m = v);
                        }
                        Ok(out.kernel_weight)
                    })*
                }
            }
        }
    };
}

/// The two kinds of policy of one shape.
pub(crate) enum Kind<F, Q> {
    F32(F),
    Fixed(Q),
}

shapes!(
    S1A1 = (1, 1),
    S1A2 = (1, 2),
    S1A3 = (1, 3),
    S2A1 = (2, 1),
    S2A2 = (2, 2),
    S2A3 = (2, 3),
    S3A1 = (3, 1),
    S3A2 = (3, 2),
    S3A3 = (3, 3),
    S4A1 = (4, 1),
    S4A2 = (4, 2),
    S4A3 = (4, 3),
    S5A1 = (5, 1),
    S5A2 = (5, 2),
    S5A3 = (5, 3),
    S6A1 = (6, 1),
    S6A2 = (6, 2),
    S6A3 = (6, 3),
);
