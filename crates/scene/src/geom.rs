//! Planar polygon predicates on the XZ plane, shared by validation and the mesh builders.

use glam::{Vec2, Vec3};

/// Projects a ground point to the plane coordinates used by the predicates below: `(x, -z)`, so
/// that a positive signed area means counter-clockwise seen from above (+y looking down).
pub fn ground_xy(p: Vec3) -> Vec2 {
    Vec2::new(p.x, -p.z)
}

/// Twice-free signed area: positive when counter-clockwise seen from above.
pub fn signed_area_xz(points: &[Vec3]) -> f32 {
    let n = points.len();
    let mut twice = 0.0f64;
    for i in 0..n {
        let a = ground_xy(points[i]);
        let b = ground_xy(points[(i + 1) % n]);
        twice += a.x as f64 * b.y as f64 - b.x as f64 * a.y as f64;
    }
    (twice * 0.5) as f32
}

fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    let (ax, ay, bx, by, cx, cy) = (a.x as f64, a.y as f64, b.x as f64, b.y as f64, c.x as f64, c.y as f64);
    (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
}

fn on_segment(a: Vec2, b: Vec2, p: Vec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// True when the closed segments `a0-a1` and `b0-b1` share at least one point.
/// Whether `p`, seen from above, lies on the open strip of quads between `left[i]`, `left[i+1]`,
/// `right[i+1]` and `right[i]` (a tunnel or a stretch of road).
pub fn inside_strip_xz(left: &[Vec3], right: &[Vec3], p: Vec3) -> bool {
    let q = ground_xy(p);
    let count = left.len().min(right.len());
    let inside_triangle = |a: Vec2, b: Vec2, c: Vec2| {
        let side = |u: Vec2, v: Vec2| (v - u).perp_dot(q - u);
        let (d0, d1, d2) = (side(a, b), side(b, c), side(c, a));
        (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
    };
    (1..count).any(|i| {
        let [l0, l1, r0, r1] = [left[i - 1], left[i], right[i - 1], right[i]].map(ground_xy);
        inside_triangle(l0, l1, r1) || inside_triangle(l0, r1, r0)
    })
}

pub fn segments_intersect(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> bool {
    let d1 = orient(b0, b1, a0);
    let d2 = orient(b0, b1, a1);
    let d3 = orient(a0, a1, b0);
    let d4 = orient(a0, a1, b1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on_segment(b0, b1, a0))
        || (d2 == 0.0 && on_segment(b0, b1, a1))
        || (d3 == 0.0 && on_segment(a0, a1, b0))
        || (d4 == 0.0 && on_segment(a0, a1, b1))
}

/// Finds two non-adjacent edges of the closed polygon that touch, if any: `Some((i, j))` means
/// edge `i -> i+1` meets edge `j -> j+1`.
pub fn self_intersection_xz(points: &[Vec3]) -> Option<(usize, usize)> {
    let n = points.len();
    let p: Vec<Vec2> = points.iter().map(|&q| ground_xy(q)).collect();
    for i in 0..n {
        for j in (i + 1)..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if segments_intersect(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Ear-clipping triangulation of a simple polygon (concave allowed) projected on the XZ plane.
/// Returns `n - 2` index triples into `points`, each counter-clockwise seen from above (+y),
/// whichever way the polygon runs. Collinear and repeated corners are tolerated: a corner is an
/// ear only if it is strictly convex and no other corner lies inside or on its triangle; when
/// no such ear remains (degenerate input) the flattest corner is cut so the count stays `n - 2`.
pub fn triangulate_polygon_xz(points: &[Vec3]) -> Vec<[u32; 3]> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    let plane: Vec<Vec2> = points.iter().map(|&p| ground_xy(p)).collect();
    let mut remaining: Vec<usize> = (0..n).collect();
    if signed_area_xz(points) < 0.0 {
        remaining.reverse();
    }
    let mut triangles = Vec::with_capacity(n - 2);
    while remaining.len() > 3 {
        let count = remaining.len();
        let corner = |k: usize| {
            let previous = remaining[(k + count - 1) % count];
            let next = remaining[(k + 1) % count];
            (previous, remaining[k], next)
        };
        let is_ear = |k: usize| {
            let (a, b, c) = corner(k);
            orient(plane[a], plane[b], plane[c]) > 0.0
                && !remaining.iter().any(|&other| {
                    other != a
                        && other != b
                        && other != c
                        && plane[other] != plane[a]
                        && plane[other] != plane[b]
                        && plane[other] != plane[c]
                        && point_in_closed_triangle(plane[other], plane[a], plane[b], plane[c])
                })
        };
        let chosen = (0..count).find(|&k| is_ear(k)).unwrap_or_else(|| {
            (0..count)
                .max_by(|&i, &j| {
                    let area = |k: usize| {
                        let (a, b, c) = corner(k);
                        orient(plane[a], plane[b], plane[c])
                    };
                    area(i).total_cmp(&area(j))
                })
                .unwrap_or(0)
        });
        let (a, b, c) = corner(chosen);
        triangles.push([a as u32, b as u32, c as u32]);
        remaining.remove(chosen);
    }
    triangles.push([remaining[0] as u32, remaining[1] as u32, remaining[2] as u32]);
    triangles
}

/// True when `p` lies inside the counter-clockwise triangle `a, b, c` or on its boundary.
fn point_in_closed_triangle(p: Vec2, a: Vec2, b: Vec2, c: Vec2) -> bool {
    orient(a, b, p) >= 0.0 && orient(b, c, p) >= 0.0 && orient(c, a, p) >= 0.0
}
