//! coordinator probe: the harmonic map seen from outside.
