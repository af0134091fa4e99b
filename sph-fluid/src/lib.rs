//! sph-fluid
