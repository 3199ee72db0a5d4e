//! FMU
