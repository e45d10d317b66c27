//! Property tests of the wire layout and the snapshot codec, over arbitrary inputs.

use interface::wire::field_range;
use interface::{Field, FieldSet, snapshot};
use proptest::prelude::*;

proptest! {
    /// Any set of fields lays out without gaps or overlaps, in wire order: what a sender writes
    /// where `field_range` says is what the receiver reads.
    #[test]
    fn field_ranges_partition_the_payload(mask in 0u32..32, vertices in 1usize..500) {
        let set = FieldSet(mask);
        let mut next = 0;
        for f in Field::ALL {
            match field_range(set, f, vertices) {
                Some(r) => {
                    prop_assert!(set.contains(f));
                    prop_assert_eq!(r.start, next);
                    prop_assert_eq!(r.len(), 2 * vertices);
                    next = r.end;
                }
                None => prop_assert!(!set.contains(f)),
            }
        }
        prop_assert_eq!(next, set.len() * 2 * vertices);
    }

    /// Snapshots give back every bit, NaN payloads and signed zeros included.
    #[test]
    fn snapshots_round_trip_bit_for_bit(
        bits in proptest::collection::vec(any::<u64>(), 0..200),
        step in any::<u64>(),
    ) {
        let values: Vec<f64> = bits.iter().map(|b| f64::from_bits(*b)).collect();
        let bytes = snapshot::encode(&(step, &values));
        let (s, back): (u64, Vec<f64>) = snapshot::decode(&bytes).unwrap();
        prop_assert_eq!(s, step);
        prop_assert_eq!(back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), bits);
    }

    /// A truncated snapshot is refused, never misread.
    #[test]
    fn truncated_snapshots_are_refused(
        values in proptest::collection::vec(any::<f64>(), 1..50),
        cut in 1usize..8,
    ) {
        let bytes = snapshot::encode(&values);
        let short = &bytes[..bytes.len() - cut];
        prop_assert!(snapshot::decode::<Vec<f64>>(short).is_err());
    }
}
