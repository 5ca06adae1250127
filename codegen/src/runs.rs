//! Runs of repeating shapes: the compression behind every stage loop the
//! generator emits. A sequence of items (a shape and the bases it sits at:
//! storage positions, first variable, first row, …) becomes the distinct
//! shapes and runs of consecutive items of one shape whose bases all
//! advance by constant strides, so each run is emitted as one loop over a
//! body written once per shape.

/// A run of consecutive items of one shape whose bases advance by constant
/// strides.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Run {
    /// Index of the shape.
    pub shape: usize,
    /// Bases of the first item.
    pub base: Vec<usize>,
    /// Stride of each base between items.
    pub stride: Vec<usize>,
    /// Number of items.
    pub count: usize,
}

/// The distinct shapes of `items` (shape, bases) and their runs, in order.
/// Bases only grow along a run: an item with a base below the run's first
/// starts a new one.
pub fn runs<S: PartialEq>(items: impl IntoIterator<Item = (S, Vec<usize>)>) -> (Vec<S>, Vec<Run>) {
    let mut shapes: Vec<S> = Vec::new();
    let mut runs: Vec<Run> = Vec::new();
    for (shape, base) in items {
        let id = match shapes.iter().position(|s| *s == shape) {
            Some(k) => k,
            None => {
                shapes.push(shape);
                shapes.len() - 1
            }
        };
        if let Some(last) = runs.last_mut()
            && last.shape == id
            && let Some(stride) = continued(last, &base)
        {
            last.stride = stride;
            last.count += 1;
            continue;
        }
        runs.push(Run {
            shape: id,
            stride: vec![0; base.len()],
            base,
            count: 1,
        });
    }
    (shapes, runs)
}

/// The strides of `run` once an item at `base` is appended: `base`'s
/// offsets from the run's first if it has one item, else its strides if
/// `base` continues them; `None` if it does not.
fn continued(run: &Run, base: &[usize]) -> Option<Vec<usize>> {
    if base.len() != run.base.len() {
        return None;
    }
    let d = base
        .iter()
        .zip(&run.base)
        .map(|(&n, &o)| n.checked_sub(o))
        .collect::<Option<Vec<usize>>>()?;
    if run.count == 1 {
        return Some(d);
    }
    d.iter()
        .zip(&run.stride)
        .all(|(&d, &s)| d == s * run.count)
        .then(|| run.stride.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeating_items_at_constant_strides_are_one_run() {
        let items = [
            ("a", vec![0, 10]),
            ("b", vec![5, 10]),
            ("b", vec![7, 13]),
            ("b", vec![9, 16]),
            ("b", vec![10, 19]),
        ];
        let (shapes, runs) = runs(items.iter().cloned());
        assert_eq!(shapes, ["a", "b"]);
        let got: Vec<_> = runs
            .iter()
            .map(|r| (r.shape, r.base.clone(), r.stride.clone(), r.count))
            .collect();
        // the fourth "b" breaks the stride (1 instead of 2): a new run
        assert_eq!(
            got,
            [
                (0, vec![0, 10], vec![0, 0], 1),
                (1, vec![5, 10], vec![2, 3], 3),
                (1, vec![10, 19], vec![0, 0], 1)
            ]
        );
    }
}
