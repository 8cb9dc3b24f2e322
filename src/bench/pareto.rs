//! The Pareto front of settings measured on two costs (time and error): the settings that no
//! other setting beats on both.

/// Indices of the points on the front of `points` (cost pairs, lower is better on both), in
/// order of increasing first cost. A point is on it when no other point is at most as costly on
/// both and cheaper on one; of exact duplicates the first is kept. Non-finite points are never
/// on it.
pub fn front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    // By time, then by error, then by index: the first of a run of equal times is its best.
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
            .then(a.cmp(&b))
    });
    let mut front = Vec::new();
    let mut best_error = f64::INFINITY;
    for i in order {
        if points[i].1 < best_error {
            best_error = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point is dominated if another is no worse on both and better on one.
    fn dominated(points: &[(f64, f64)], i: usize) -> bool {
        points.iter().enumerate().any(|(j, p)| {
            j != i
                && p.0 <= points[i].0
                && p.1 <= points[i].1
                && (p.0 < points[i].0 || p.1 < points[i].1)
        })
    }

    #[test]
    fn the_front_is_the_undominated_points_by_increasing_time() {
        let points = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 1.0),
            (2.5, 3.0),
            (0.5, 9.0),
        ];
        assert_eq!(front(&points), vec![5, 0, 1, 3]);
        for i in 0..points.len() {
            assert_eq!(
                front(&points).contains(&i),
                !dominated(&points, i),
                "point {i}"
            );
        }
    }

    #[test]
    fn ties_and_non_finite_points() {
        // Equal times: only the lower error; exact duplicates: the first.
        assert_eq!(front(&[(1.0, 2.0), (1.0, 1.0)]), vec![1]);
        assert_eq!(front(&[(1.0, 1.0), (1.0, 1.0)]), vec![0]);
        assert_eq!(
            front(&[(f64::NAN, 0.0), (1.0, 1.0), (2.0, f64::INFINITY)]),
            vec![1]
        );
        assert!(front(&[]).is_empty());
    }
}
