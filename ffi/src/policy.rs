//! The policy loaded storage holds: one enum over the shapes this library is built with
//! (cargo features `s1a1` .. `s6a3`, all by default: 1 to 6 state dims, 1 to 3 action dims),
//! each `f32` or fixed point (features `f32`, `fixed-point`), decoded from a checked
//! snapshot frame. A shape or kind left out is neither compiled nor linked.

#[cfg(not(all(feature = "f32", feature = "fixed-point")))]
use crate::codes::E_UNSUPPORTED_KIND;
use crate::codes::{snapshot_code, E_SHAPE, E_STATE, E_UNSUPPORTED_SHAPE};
use lawer_runtime::controller::Evaluate;
#[cfg(feature = "f32")]
use lawer_runtime::Policy;
#[cfg(feature = "fixed-point")]
use lawer_runtime::QuantizedPolicy;
use lawer_shared::snapshot;

#[cfg(not(any(feature = "f32", feature = "fixed-point")))]
compile_error!("lawer-ffi: enable at least one kind of policy (features f32, fixed-point)");

/// The policy of one shape, of whichever kind the snapshot is.
pub(crate) enum Kind<const S: usize, const A: usize> {
    #[cfg(feature = "f32")]
    F32(Policy<'static, S, A>),
    #[cfg(feature = "fixed-point")]
    Fixed(QuantizedPolicy<'static, S, A>),
}

impl<const S: usize, const A: usize> Kind<S, A> {
    fn load(frame: snapshot::Frame<'static>) -> Result<Self, i32> {
        if frame.quantized {
            #[cfg(feature = "fixed-point")]
            return QuantizedPolicy::<S, A>::from_frame(frame)
                .map(Kind::Fixed)
                .map_err(snapshot_code);
            #[cfg(not(feature = "fixed-point"))]
            {
                lawer_shared::quant::decode_frame(&frame).map_err(snapshot_code)?;
                Err(E_UNSUPPORTED_KIND)
            }
        } else {
            #[cfg(feature = "f32")]
            return Policy::<S, A>::from_frame(frame)
                .map(Kind::F32)
                .map_err(snapshot_code);
            #[cfg(not(feature = "f32"))]
            {
                snapshot::decode_frame(&frame).map_err(snapshot_code)?;
                Err(E_UNSUPPORTED_KIND)
            }
        }
    }

    /// Runs `f` on the policy, whichever kind it is.
    fn with<R>(&self, f: impl FnOnce(&dyn Evaluate<S, A>) -> R) -> R {
        match self {
            #[cfg(feature = "f32")]
            Kind::F32(p) => f(p),
            #[cfg(feature = "fixed-point")]
            Kind::Fixed(p) => f(p),
        }
    }
}

/// What the C functions ask of a loaded policy, whatever its shape.
pub(crate) trait Loaded {
    /// `(state dims, action dims)`.
    fn shape(&self) -> (usize, usize);
    /// Evaluates at `state`, writes mean and std; returns the kernel weight.
    fn evaluate(
        &self,
        state: &[f32],
        mean: &mut [f32],
        std: Option<&mut [f32]>,
    ) -> Result<f32, i32>;
    /// The content digest of the snapshot.
    fn content_digest(&self) -> [u8; 32];
    /// Support points and cut-off `d^2`.
    fn size(&self) -> (usize, f32);
    /// Whether it is fixed point.
    fn fixed_point(&self) -> bool;
    /// The golden self-test of [`crate::selftest`].
    fn selftest(&self, golden: &crate::selftest::Flat<'_>) -> Result<(), (i32, usize)>;
}

impl<const S: usize, const A: usize> Loaded for Kind<S, A> {
    fn shape(&self) -> (usize, usize) {
        (S, A)
    }

    fn evaluate(
        &self,
        state: &[f32],
        mean: &mut [f32],
        std: Option<&mut [f32]>,
    ) -> Result<f32, i32> {
        let s: [f32; S] = state.try_into().map_err(|_| E_SHAPE)?;
        let out = self.with(|p| p.evaluate(&s)).map_err(|_| E_STATE)?;
        mean.iter_mut().zip(out.mean).for_each(|(m, v)| *m = v);
        if let Some(std) = std {
            std.iter_mut().zip(out.std).for_each(|(m, v)| *m = v);
        }
        Ok(out.kernel_weight)
    }

    fn content_digest(&self) -> [u8; 32] {
        self.with(|p| p.content_digest())
    }

    fn size(&self) -> (usize, f32) {
        match self {
            #[cfg(feature = "f32")]
            Kind::F32(p) => (p.support_len(), p.cutoff()),
            #[cfg(feature = "fixed-point")]
            Kind::Fixed(p) => (p.support_len(), p.payload().cutoff),
        }
    }

    fn fixed_point(&self) -> bool {
        match self {
            #[cfg(feature = "f32")]
            Kind::F32(_) => false,
            #[cfg(feature = "fixed-point")]
            Kind::Fixed(_) => true,
        }
    }

    fn selftest(&self, golden: &crate::selftest::Flat<'_>) -> Result<(), (i32, usize)> {
        self.with(|p| crate::selftest::run::<S, A>(p, golden))
    }
}

macro_rules! shapes {
    ($($variant:ident = ($s:literal, $a:literal, $feature:literal)),* $(,)?) => {
        /// A loaded policy of any shape this library is built with, f32 or fixed point.
        pub(crate) enum AnyPolicy {
            $(#[cfg(feature = $feature)] $variant(Kind<$s, $a>),)*
        }

        #[cfg(not(any($(feature = $feature),*)))]
        compile_error!("lawer-ffi: enable at least one shape (features s1a1 .. s6a3, or all-shapes)");

        impl AnyPolicy {
            /// Decodes a checked (and, if asked, verified) `frame` as a policy of `s` x `a` dims.
            pub(crate) fn load(frame: snapshot::Frame<'static>, s: usize, a: usize) -> Result<Self, i32> {
                match (s, a) {
                    $(#[cfg(feature = $feature)] ($s, $a) => Kind::load(frame).map(AnyPolicy::$variant),)*
                    // A shape without code here: the snapshot's own errors come first.
                    _ => {
                        if frame.quantized {
                            lawer_shared::quant::decode_frame(&frame).map_err(snapshot_code)?;
                        } else {
                            snapshot::decode_frame(&frame).map_err(snapshot_code)?;
                        }
                        Err(E_UNSUPPORTED_SHAPE)
                    }
                }
            }

            /// The policy, whatever its shape.
            pub(crate) fn get(&self) -> &dyn Loaded {
                match self {
                    $(#[cfg(feature = $feature)] AnyPolicy::$variant(p) => p,)*
                }
            }
        }
    };
}

shapes!(
    S1A1 = (1, 1, "s1a1"),
    S1A2 = (1, 2, "s1a2"),
    S1A3 = (1, 3, "s1a3"),
    S2A1 = (2, 1, "s2a1"),
    S2A2 = (2, 2, "s2a2"),
    S2A3 = (2, 3, "s2a3"),
    S3A1 = (3, 1, "s3a1"),
    S3A2 = (3, 2, "s3a2"),
    S3A3 = (3, 3, "s3a3"),
    S4A1 = (4, 1, "s4a1"),
    S4A2 = (4, 2, "s4a2"),
    S4A3 = (4, 3, "s4a3"),
    S5A1 = (5, 1, "s5a1"),
    S5A2 = (5, 2, "s5a2"),
    S5A3 = (5, 3, "s5a3"),
    S6A1 = (6, 1, "s6a1"),
    S6A2 = (6, 2, "s6a2"),
    S6A3 = (6, 3, "s6a3"),
);
