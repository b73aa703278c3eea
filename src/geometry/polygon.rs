//! Polygons given as vertex lists (rooms, tables, key-point regions).

/// Even–odd point-in-polygon test of `(x, y)` against the polygon through `poly`'s vertices (in
/// either winding; the closing edge is implied). Points exactly on an edge may fall either side.
pub fn point_in_polygon<P: Copy + Into<[f64; 2]>>(poly: &[P], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let [xi, yi] = poly[i].into();
        let [xj, yj] = poly[j].into();
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_outside_and_both_vertex_types() {
        let sq = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
        assert!(point_in_polygon(&sq, 1.0, 1.0));
        assert!(!point_in_polygon(&sq, 3.0, 1.0));
        assert!(!point_in_polygon(&sq, 1.0, -0.1));
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        assert!(point_in_polygon(&l, 0.5, 1.5));
        assert!(!point_in_polygon(&l, 1.5, 1.5));
        assert!(!point_in_polygon::<[f64; 2]>(&[], 0.0, 0.0));
    }
}
