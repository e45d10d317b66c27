//! End conditions of the strip and the rigid-body motions they leave free.

use serde::{Deserialize, Serialize};

/// How one end of the strip is supported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum End {
    /// Deflection and slope held: `w = w' = 0`.
    Clamped,
    /// Deflection held, free to rotate: `w = w'' = 0` (no moment).
    Pinned,
    /// Nothing held: `w'' = w''' = 0` (no moment, no shear force).
    Free,
    /// Slope held, free to translate: `w' = w''' = 0` (no shear force).
    Sliding,
}

impl End {
    /// Every end condition, for sweeps.
    pub const ALL: [End; 4] = [End::Clamped, End::Pinned, End::Free, End::Sliding];

    /// The orders of the derivatives of `w` that vanish at this end.
    pub const fn vanishing_derivatives(self) -> [usize; 2] {
        match self {
            End::Clamped => [0, 1],
            End::Pinned => [0, 2],
            End::Free => [2, 3],
            End::Sliding => [1, 3],
        }
    }

    /// The scene name (`"clamped"`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            End::Clamped => "clamped",
            End::Pinned => "pinned",
            End::Free => "free",
            End::Sliding => "sliding",
        }
    }

    /// Whether the end leaves the deflection free (free or sliding).
    const fn translates(self) -> bool {
        matches!(self, End::Free | End::Sliding)
    }

    /// Whether the end leaves the slope free (pinned or free).
    const fn rotates(self) -> bool {
        matches!(self, End::Pinned | End::Free)
    }
}

/// A rigid-body motion `w(x) = a + b x` the supports allow (zero frequency).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RigidMotion {
    /// Uniform translation.
    Translation,
    /// Rotation about the point `x = pivot` (m from the left end).
    Rotation {
        /// Where the strip does not move.
        pivot: f64,
    },
}

/// The rigid-body motions a strip of `length` with these ends allows, translation first.
///
/// Translation needs both ends free to translate; rotation needs both free to rotate and at most
/// one deflection held (about that pin, or about the centre of mass when nothing is held, which
/// keeps it orthogonal to the translation).
pub fn rigid_motions(ends: [End; 2], length: f64) -> Vec<RigidMotion> {
    let [left, right] = ends;
    let mut out = Vec::new();
    if left.translates() && right.translates() {
        out.push(RigidMotion::Translation);
    }
    if left.rotates() && right.rotates() {
        match (left, right) {
            (End::Free, End::Free) => out.push(RigidMotion::Rotation {
                pivot: 0.5 * length,
            }),
            (End::Pinned, End::Free) => out.push(RigidMotion::Rotation { pivot: 0.0 }),
            (End::Free, End::Pinned) => out.push(RigidMotion::Rotation { pivot: length }),
            _ => {} // pinned-pinned: no rigid motion
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_motion_counts() {
        let count = |l, r| rigid_motions([l, r], 1.0).len();
        use End::*;
        assert_eq!(count(Free, Free), 2);
        assert_eq!(count(Free, Sliding), 1);
        assert_eq!(count(Sliding, Free), 1);
        assert_eq!(count(Sliding, Sliding), 1);
        assert_eq!(count(Pinned, Free), 1);
        assert_eq!(count(Free, Pinned), 1);
        for (l, r) in [
            (Clamped, Clamped),
            (Clamped, Free),
            (Clamped, Pinned),
            (Clamped, Sliding),
            (Pinned, Pinned),
            (Pinned, Sliding),
        ] {
            assert_eq!(count(l, r), 0, "{l:?}-{r:?}");
            assert_eq!(count(r, l), 0, "{r:?}-{l:?}");
        }
    }
}
