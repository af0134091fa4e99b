//! sph-solve
