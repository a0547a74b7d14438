//! adl-precond: placeholder, filled in below.
