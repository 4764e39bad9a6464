//! Integration tests, linked as one binary: every shipped scenario end to end (quick
//! protocols), and the eigenvalue regression against `tests/golden/`.

mod scenarios;
