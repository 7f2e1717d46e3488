//! Small planar geometry in f64: polygons (area, perimeter, hull, containment, overlap,
//! distance) and scanline filling of pixel-space polygons.

/// A point or vector, metres (world) or pixels (image).
pub(crate) type P2 = (f64, f64);

/// Signed area (positive for counter-clockwise vertices).
pub(crate) fn signed_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    let mut twice = 0.0;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        twice += a.0 * b.1 - b.0 * a.1;
    }
    twice / 2.0
}

/// Perimeter length.
pub(crate) fn perimeter(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            (b.0 - a.0).hypot(b.1 - a.1)
        })
        .sum()
}

/// Circularity `4 pi A / P^2` (1 for a disc).
pub(crate) fn circularity(poly: &[P2]) -> f64 {
    let p = perimeter(poly);
    if p <= 0.0 {
        return 0.0;
    }
    4.0 * std::f64::consts::PI * signed_area(poly).abs() / (p * p)
}

/// Area centroid of a simple polygon.
pub(crate) fn centroid(poly: &[P2]) -> P2 {
    let n = poly.len();
    let (mut cx, mut cy, mut twice) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let cross = a.0 * b.1 - b.0 * a.1;
        twice += cross;
        cx += (a.0 + b.0) * cross;
        cy += (a.1 + b.1) * cross;
    }
    if twice.abs() < 1e-18 {
        let k = n.max(1) as f64;
        return (
            poly.iter().map(|p| p.0).sum::<f64>() / k,
            poly.iter().map(|p| p.1).sum::<f64>() / k,
        );
    }
    (cx / (3.0 * twice), cy / (3.0 * twice))
}

/// Convex hull, counter-clockwise, without collinear points (Andrew's monotone chain).
pub(crate) fn convex_hull(points: &[P2]) -> Vec<P2> {
    let mut pts: Vec<P2> = points.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: P2, a: P2, b: P2| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut hull: Vec<P2> = Vec::with_capacity(pts.len() * 2);
    // Lower hull left to right, then upper hull right to left, never popping into the lower one.
    for pass in 0..2 {
        let floor = if pass == 0 { 2 } else { hull.len() + 1 };
        let points: Box<dyn Iterator<Item = &P2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev().skip(1))
        };
        for &p in points {
            while hull.len() >= floor && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
    }
    hull.pop();
    hull
}

/// Even-odd point-in-polygon test (any simple polygon).
pub(crate) fn contains(poly: &[P2], p: P2) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < (b.0 - a.0) * (p.1 - a.1) / (b.1 - a.1) + a.0 {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Distance from a point to a segment.
fn point_segment_distance(p: P2, a: P2, b: P2) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// Distance from a point to a polygon's outline, 0 inside.
pub(crate) fn point_distance(poly: &[P2], p: P2) -> f64 {
    if contains(poly, p) {
        return 0.0;
    }
    let n = poly.len();
    (0..n)
        .map(|i| point_segment_distance(p, poly[i], poly[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Whether two segments cross or touch.
fn segments_intersect(a: P2, b: P2, c: P2, d: P2) -> bool {
    let orient = |p: P2, q: P2, r: P2| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    point_segment_distance(a, c, d) == 0.0
        || point_segment_distance(b, c, d) == 0.0
        || point_segment_distance(c, a, b) == 0.0
        || point_segment_distance(d, a, b) == 0.0
}

/// Distance between two simple polygons, 0 when they overlap or touch.
pub(crate) fn polygon_distance(a: &[P2], b: &[P2]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    if contains(a, b[0]) || contains(b, a[0]) {
        return 0.0;
    }
    let (na, nb) = (a.len(), b.len());
    let mut best = f64::INFINITY;
    for i in 0..na {
        let (p, q) = (a[i], a[(i + 1) % na]);
        for j in 0..nb {
            let (r, s) = (b[j], b[(j + 1) % nb]);
            if segments_intersect(p, q, r, s) {
                return 0.0;
            }
            best = best
                .min(point_segment_distance(p, r, s))
                .min(point_segment_distance(r, p, q));
        }
    }
    best
}

/// The corners of a rectangle of half-extents `(hx, hy)` centred at `c`, turned by `theta`,
/// counter-clockwise.
pub(crate) fn rectangle(c: P2, hx: f64, hy: f64, theta: f64) -> Vec<P2> {
    let (s, co) = theta.sin_cos();
    [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
        .iter()
        .map(|&(x, y)| (c.0 + co * x - s * y, c.1 + s * x + co * y))
        .collect()
}

/// Axis-aligned bounds `(min_x, min_y, max_x, max_y)`.
pub(crate) fn bounds(poly: &[P2]) -> (f64, f64, f64, f64) {
    poly.iter().fold(
        (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.min(p.1), c.max(p.0), d.max(p.1)),
    )
}

/// Calls `f(u, v)` for every pixel of a `width x height` image whose centre `(u + 0.5, v + 0.5)`
/// lies inside the polygon (even-odd rule), row by row.
pub(crate) fn fill_polygon(poly_px: &[P2], width: u32, height: u32, mut f: impl FnMut(u32, u32)) {
    let n = poly_px.len();
    if n < 3 {
        return;
    }
    let (_, min_y, _, max_y) = bounds(poly_px);
    if !(min_y.is_finite() && max_y.is_finite()) {
        return;
    }
    let v_start = (min_y - 0.5).ceil().max(0.0) as u32;
    let v_end = ((max_y - 0.5).floor().min(f64::from(height) - 1.0)).max(-1.0);
    if v_end < 0.0 {
        return;
    }
    let v_end = v_end as u32;
    let mut crossings: Vec<f64> = Vec::with_capacity(8);
    for v in v_start..=v_end {
        let y = f64::from(v) + 0.5;
        crossings.clear();
        for i in 0..n {
            let (a, b) = (poly_px[i], poly_px[(i + 1) % n]);
            if (a.1 <= y) != (b.1 <= y) {
                crossings.push(a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1));
            }
        }
        crossings.sort_by(f64::total_cmp);
        for pair in crossings.chunks_exact(2) {
            let u_start = (pair[0] - 0.5).ceil().max(0.0);
            let u_end = (pair[1] - 0.5).floor().min(f64::from(width) - 1.0);
            if u_end < u_start {
                continue;
            }
            for u in (u_start as u32)..=(u_end as u32) {
                f(u, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_measures() {
        let sq = rectangle((1.0, 2.0), 0.5, 0.5, 0.0);
        assert!((signed_area(&sq) - 1.0).abs() < 1e-12);
        assert!((perimeter(&sq) - 4.0).abs() < 1e-12);
        assert!((circularity(&sq) - std::f64::consts::PI / 4.0).abs() < 1e-12);
        let c = centroid(&sq);
        assert!((c.0 - 1.0).abs() < 1e-12 && (c.1 - 2.0).abs() < 1e-12);
        assert!(contains(&sq, (1.2, 2.3)) && !contains(&sq, (1.6, 2.0)));
        assert!((point_distance(&sq, (2.5, 2.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn hull_and_distance() {
        let pts = [(0.0, 0.0), (1.0, 0.0), (0.5, 0.2), (1.0, 1.0), (0.0, 1.0)];
        let hull = convex_hull(&pts);
        assert_eq!(hull.len(), 4);
        assert!(signed_area(&hull) > 0.0);
        let a = rectangle((0.0, 0.0), 1.0, 1.0, 0.0);
        let b = rectangle((3.0, 0.0), 1.0, 1.0, 0.0);
        assert!((polygon_distance(&a, &b) - 1.0).abs() < 1e-12);
        let c = rectangle((1.5, 0.0), 1.0, 1.0, 0.3);
        assert_eq!(polygon_distance(&a, &c), 0.0);
    }

    #[test]
    fn filling_counts_pixel_centres() {
        // A 10 x 4 pixel rectangle from (2, 3) to (12, 7).
        let poly = [(2.0, 3.0), (12.0, 3.0), (12.0, 7.0), (2.0, 7.0)];
        let mut n = 0;
        fill_polygon(&poly, 100, 100, |u, v| {
            assert!((2..12).contains(&u) && (3..7).contains(&v));
            n += 1;
        });
        assert_eq!(n, 40);
        // Clipped by the image border.
        let mut m = 0;
        fill_polygon(&poly, 5, 5, |_, _| m += 1);
        assert_eq!(m, 3 * 2);
    }
}
