//! adl-sim: placeholder, filled in below.
