//! Deduplication by bit pattern: the one loop behind the elastic rest
//! state's palettes ([`crate::gradients`] per pair, [`crate::frames`] per
//! solid). Solids sampled on lattices repeat their rest quantities, which
//! are then kept once each with a 2-byte index per item; equal bit
//! patterns read back as the very values stored, so nothing computed from
//! them changes.

use std::collections::HashMap;
use std::hash::Hash;

/// The distinct items of `items` by `key` (an exact bit pattern), as the
/// position of each one's first occurrence, in order of first occurrence,
/// and per item the index of its value among them; None when there are
/// more than `max_values` (at most `u16::MAX + 1`) distinct ones.
pub(crate) fn dedupe<T, K: Hash + Eq>(
    items: &[T],
    max_values: usize,
    key: impl Fn(&T) -> K,
) -> Option<(Vec<usize>, Vec<u16>)> {
    let max_values = max_values.min(usize::from(u16::MAX) + 1);
    let mut slot: HashMap<K, u16> = HashMap::new();
    let mut first = Vec::new();
    let mut index = Vec::with_capacity(items.len());
    for (position, item) in items.iter().enumerate() {
        let k = match slot.entry(key(item)) {
            std::collections::hash_map::Entry::Occupied(e) => *e.get(),
            std::collections::hash_map::Entry::Vacant(e) => {
                if first.len() == max_values {
                    return None;
                }
                let k = first.len() as u16;
                first.push(position);
                *e.insert(k)
            }
        };
        index.push(k);
    }
    Some((first, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_occurrences_in_order_and_an_index_per_item() {
        let items = [5, 7, 5, 9, 7, 5];
        let (first, index) = dedupe(&items, 3, |&x| x).expect("3 distinct");
        assert_eq!(first, vec![0, 1, 3]);
        assert_eq!(index, vec![0, 1, 0, 2, 1, 0]);
        for (item, &k) in items.iter().zip(&index) {
            assert_eq!(items[first[k as usize]], *item);
        }
        assert!(dedupe(&items, 2, |&x| x).is_none());
        assert_eq!(dedupe::<i32, i32>(&[], 0, |&x| x), Some((vec![], vec![])));
    }

    #[test]
    fn the_index_width_bounds_the_values() {
        let items: Vec<u32> = (0..=u32::from(u16::MAX) + 1).collect();
        assert!(dedupe(&items, usize::MAX, |&x| x).is_none());
        let (first, _) = dedupe(&items[..items.len() - 1], usize::MAX, |&x| x).expect("fits");
        assert_eq!(first.len(), usize::from(u16::MAX) + 1);
    }
}
