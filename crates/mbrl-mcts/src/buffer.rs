//! Scratch buffers of the trees.
//!
//! Root-parallel trees run on different threads and write their scratch buffers (the
//! path of a simulation, the legal moves, a rollout's moves) at every step. Buffers made
//! one after the other on one thread sit next to each other on the heap; if the written
//! heads of two trees' buffers shared a cache line, the two cores would pass the line
//! back and forth (false sharing). Every scratch buffer therefore starts with room for
//! at least [`MIN_BYTES`], which keeps the heads of different buffers on different
//! lines, and the trees themselves are aligned to 128 bytes.

/// The smallest capacity, in bytes, of a scratch buffer.
pub(crate) const MIN_BYTES: usize = 256;

/// An empty buffer with room for at least [`MIN_BYTES`] (and 16 elements).
pub(crate) fn scratch<T>() -> Vec<T> {
    Vec::with_capacity((MIN_BYTES / std::mem::size_of::<T>().max(1)).max(16))
}

/// A copy of `v` with at least the room of [`scratch`] (`Vec::clone` keeps only the
/// length).
pub(crate) fn clone_scratch<T: Clone>(v: &[T]) -> Vec<T> {
    let mut out = scratch();
    out.extend_from_slice(v);
    out
}
