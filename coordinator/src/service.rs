//! The sweep service over iceoryx2.
