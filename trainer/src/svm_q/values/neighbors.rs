//! A node's neighbours: a list of at most `k` samples ordered by (squared
//! distance, sample index), so that it does not depend on the order the
//! candidates were offered in, each with its kernel weight.

/// One neighbour sample of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Nbr {
    d2: f64,
    pub(super) sample: u32,
    pub(super) w: f64,
}

/// Inserts sample `j` at squared distance `d2` into the sorted `list` of
/// at most `k` entries; whether it went in.
#[inline]
pub(super) fn insert(list: &mut Vec<Nbr>, k: usize, d2: f64, j: u32, gamma: f64) -> bool {
    let before = |n: &Nbr| n.d2 < d2 || (n.d2 == d2 && n.sample < j);
    if list.len() == k {
        match list.last() {
            Some(last) if before(last) => return false,
            _ => {}
        }
        list.pop();
    }
    let at = list.partition_point(before);
    list.insert(
        at,
        Nbr {
            d2,
            sample: j,
            w: libm::exp(-gamma * d2),
        },
    );
    true
}
