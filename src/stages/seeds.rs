//! Deterministic per-item seeds: a function of (stage draw key, item index), never of thread
//! count or scheduling, so parallel stages give bit-identical outputs at any `--jobs`.

/// A 64-bit seed for item `index` of the stage instance whose draw key is `key`
/// (`StageContext::draw_key`).
pub fn item_seed(key: &str, index: u64) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"gaitlab-item-seed");
    h.update(key.as_bytes());
    h.update(&index.to_le_bytes());
    let bytes = h.finalize();
    let mut out = [0u8; 8];
    out.copy_from_slice(&bytes.as_bytes()[..8]);
    u64::from_le_bytes(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_depend_on_key_and_index_only() {
        assert_eq!(item_seed("abc", 3), item_seed("abc", 3));
        assert_ne!(item_seed("abc", 3), item_seed("abc", 4));
        assert_ne!(item_seed("abc", 3), item_seed("abd", 3));
    }
}
