//! The worker's job loop over iceoryx2.
