//! sph-elastic
