//! Planar angular sectors: friction cones and their counter-overlap (thesis §2.3.3, Fig. 2.9).

use nalgebra::Vector2;
use std::f64::consts::{PI, TAU};

/// A closed planar sector of directions `{θ : lo ≤ θ ≤ lo + width}` (angles in rad from +x,
/// CCW), with `0 ≤ width < π`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector {
    /// Start angle, rad, in `(−π, π]`.
    pub lo: f64,
    /// Angular width, rad, in `[0, π)`.
    pub width: f64,
}

fn wrap(a: f64) -> f64 {
    let mut x = (a + PI).rem_euclid(TAU) - PI;
    if x <= -PI {
        x += TAU;
    }
    x
}

impl Sector {
    /// The friction cone of half-angle `half_angle` about `axis` (need not be unit).
    pub fn around(axis: &Vector2<f64>, half_angle: f64) -> Self {
        Self {
            lo: wrap(axis.y.atan2(axis.x) - half_angle),
            width: 2.0 * half_angle.max(0.0),
        }
    }

    /// The sector spanned by two directions (the smaller one; `None` if they are opposite).
    pub fn between(a: &Vector2<f64>, b: &Vector2<f64>) -> Option<Self> {
        let ta = a.y.atan2(a.x);
        let d = wrap(b.y.atan2(b.x) - ta);
        if (d.abs() - PI).abs() < 1e-12 {
            return None;
        }
        Some(if d >= 0.0 {
            Self {
                lo: wrap(ta),
                width: d,
            }
        } else {
            Self {
                lo: wrap(ta + d),
                width: -d,
            }
        })
    }

    /// The opposite sector `−C`.
    pub fn negated(&self) -> Self {
        Self {
            lo: wrap(self.lo + PI),
            width: self.width,
        }
    }

    /// The sector shrunk by `margin` (rad) on both sides, `None` if nothing remains.
    pub fn shrunk(&self, margin: f64) -> Option<Self> {
        (self.width >= 2.0 * margin).then(|| Self {
            lo: wrap(self.lo + margin),
            width: self.width - 2.0 * margin,
        })
    }

    /// Intersection `C ∩ D` (a sector, since both are narrower than π), `None` if empty.
    pub fn intersect(&self, other: &Sector) -> Option<Self> {
        let off = wrap(other.lo - self.lo);
        let lo = off.max(0.0);
        let hi = self.width.min(off + other.width);
        (hi >= lo).then(|| Self {
            lo: wrap(self.lo + lo),
            width: hi - lo,
        })
    }

    /// Unit direction of the first (clockwise-most) edge.
    pub fn first_edge(&self) -> Vector2<f64> {
        Vector2::new(self.lo.cos(), self.lo.sin())
    }

    /// Unit direction of the second (counter-clockwise-most) edge.
    pub fn second_edge(&self) -> Vector2<f64> {
        let t = self.lo + self.width;
        Vector2::new(t.cos(), t.sin())
    }

    /// Unit bisector direction.
    pub fn axis(&self) -> Vector2<f64> {
        let t = self.lo + 0.5 * self.width;
        Vector2::new(t.cos(), t.sin())
    }

    /// Signed angular margin of direction `d` inside the sector, rad: positive strictly inside,
    /// zero on an edge, negative outside (the angle to the nearest edge, for directions within π/2
    /// of the sector; `−∞` for the zero vector).
    pub fn margin(&self, d: &Vector2<f64>) -> f64 {
        if d.norm_squared() == 0.0 {
            return f64::NEG_INFINITY;
        }
        let rel = wrap(d.y.atan2(d.x) - self.lo - 0.5 * self.width);
        0.5 * self.width - rel.abs()
    }

    /// The two inward unit normals `(a, b)` of the sector's edges: `C = {x : a·x ≥ 0, b·x ≥ 0}`.
    pub fn inward_normals(&self) -> (Vector2<f64>, Vector2<f64>) {
        let e0 = self.first_edge();
        let e1 = self.second_edge();
        (Vector2::new(-e0.y, e0.x), Vector2::new(e1.y, -e1.x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sector_algebra() {
        let c = Sector::around(&Vector2::new(0.0, 1.0), 0.5);
        assert!((c.margin(&Vector2::new(0.0, 2.0)) - 0.5).abs() < 1e-15);
        assert!(c.margin(&Vector2::new(1.0, 0.0)) < 0.0);
        let (a, b) = c.inward_normals();
        let inside = Vector2::new(0.2, 1.0);
        assert!(a.dot(&inside) > 0.0 && b.dot(&inside) > 0.0);
        let outside = Vector2::new(1.0, 1.0);
        assert!(a.dot(&outside) < 0.0 || b.dot(&outside) < 0.0);
        let d = Sector::around(&Vector2::new(1.0, 1.0), 0.5);
        let i = c.intersect(&d).unwrap();
        // Axes π/4 apart, half-angles 0.5: overlap width 1 − π/4.
        assert!((i.width - (1.0 - PI / 4.0)).abs() < 1e-14, "{i:?}");
        assert!(c.intersect(&c.negated()).is_none());
        // Wrap-around across ±π.
        let w = Sector::around(&Vector2::new(-1.0, 0.0), 0.3);
        let v = Sector::around(&Vector2::new(-1.0, -0.1), 0.3);
        assert!(w.intersect(&v).is_some() && v.intersect(&w).is_some());
        let bt = Sector::between(&Vector2::new(1.0, 0.0), &Vector2::new(0.0, 1.0)).unwrap();
        assert!((bt.width - PI / 2.0).abs() < 1e-15 && bt.lo.abs() < 1e-15);
        let bt2 = Sector::between(&Vector2::new(0.0, 1.0), &Vector2::new(1.0, 0.0)).unwrap();
        assert_eq!(bt, bt2);
    }
}
