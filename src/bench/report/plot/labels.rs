//! Where the point labels go: beside their points, never over one another, a labelled point or
//! the legend; a label with no free place is left out. Labels are placed in the order given, so
//! the same plot always gets the same labels.

/// A box of pixels, `x0..x1` by `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl PixelBox {
    fn at(x: i32, y: i32, (width, height): (u32, u32)) -> Self {
        PixelBox {
            x0: x,
            y0: y,
            x1: x + width as i32,
            y1: y + height as i32,
        }
    }

    /// The box around a point marker of `radius`.
    pub fn around((x, y): (i32, i32), radius: i32) -> Self {
        PixelBox {
            x0: x - radius,
            y0: y - radius,
            x1: x + radius + 1,
            y1: y + radius + 1,
        }
    }

    pub fn overlaps(&self, other: &PixelBox) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    fn inside(&self, bounds: &PixelBox) -> bool {
        self.x0 >= bounds.x0 && self.y0 >= bounds.y0 && self.x1 <= bounds.x1 && self.y1 <= bounds.y1
    }
}

/// A label to place: its point (pixels), the point's marker radius and the text's size.
#[derive(Debug, Clone, Copy)]
pub struct LabelRequest {
    pub point: (i32, i32),
    pub radius: i32,
    pub size: (u32, u32),
}

/// Pixels between a marker and its label.
const CLEARANCE: i32 = 2;

/// The top-left corner of each place tried for a label, best first: above right of its point
/// (clear of a line through it), below right, above left, below left, right, left.
fn places(label: &LabelRequest) -> [(i32, i32); 6] {
    let (x, y) = label.point;
    let (width, height) = (label.size.0 as i32, label.size.1 as i32);
    let reach = label.radius + CLEARANCE;
    let (right, left) = (x + reach, x - reach - width);
    let (above, below) = (y - reach - height, y + reach);
    let middle = y - height / 2;
    [
        (right, above),
        (right, below),
        (left, above),
        (left, below),
        (right, middle),
        (left, middle),
    ]
}

/// Each label's box, or `None` where every place would leave `bounds` or overlap a label placed
/// before it or one of `obstacles` (the labelled points' markers, the legend).
pub fn place_labels(
    labels: &[LabelRequest],
    bounds: PixelBox,
    obstacles: &[PixelBox],
) -> Vec<Option<PixelBox>> {
    let mut placed: Vec<PixelBox> = Vec::new();
    labels
        .iter()
        .map(|label| {
            let free = |b: &PixelBox| {
                b.inside(&bounds)
                    && !placed.iter().any(|p| p.overlaps(b))
                    && !obstacles.iter().any(|o| o.overlaps(b))
            };
            let chosen = places(label)
                .into_iter()
                .map(|(x, y)| PixelBox::at(x, y, label.size))
                .find(free);
            placed.extend(chosen);
            chosen
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: PixelBox = PixelBox {
        x0: 0,
        y0: 0,
        x1: 400,
        y1: 300,
    };

    fn request(x: i32, y: i32) -> LabelRequest {
        LabelRequest {
            point: (x, y),
            radius: 5,
            size: (60, 14),
        }
    }

    fn markers(labels: &[LabelRequest]) -> Vec<PixelBox> {
        labels
            .iter()
            .map(|l| PixelBox::around(l.point, l.radius))
            .collect()
    }

    #[test]
    fn a_lone_label_sits_above_right_of_its_point() {
        let label = request(100, 100);
        let placed = place_labels(&[label], BOUNDS, &markers(&[label]));
        assert_eq!(
            placed,
            [Some(PixelBox {
                x0: 107,
                y0: 79,
                x1: 167,
                y1: 93
            })]
        );
    }

    #[test]
    fn crowded_labels_never_overlap_and_the_rest_are_left_out() {
        // A Pareto front's worth of points 6 px apart along a slope, and a cluster on one pixel.
        let mut labels: Vec<LabelRequest> =
            (0..30).map(|i| request(40 + 6 * i, 250 - 5 * i)).collect();
        labels.extend((0..8).map(|_| request(300, 60)));
        let obstacles = markers(&labels);
        let placed = place_labels(&labels, BOUNDS, &obstacles);
        let boxes: Vec<PixelBox> = placed.iter().flatten().copied().collect();
        for (i, a) in boxes.iter().enumerate() {
            assert!(a.inside(&BOUNDS), "{a:?}");
            assert!(
                !obstacles.iter().any(|o| o.overlaps(a)),
                "{a:?} covers a point"
            );
            for b in &boxes[i + 1..] {
                assert!(!a.overlaps(b), "{a:?} and {b:?} overlap");
            }
        }
        assert!(boxes.len() >= 8, "only {} labels placed", boxes.len());
        assert!(boxes.len() < labels.len(), "every crowded label was placed");
        assert_eq!(placed, place_labels(&labels, BOUNDS, &obstacles));
    }

    #[test]
    fn a_label_at_the_edge_moves_inside() {
        let label = request(395, 10);
        let placed = place_labels(&[label], BOUNDS, &[]).remove(0).unwrap();
        assert!(placed.inside(&BOUNDS));
        assert!(placed.x1 <= 395 - 5, "{placed:?}");
    }
}
