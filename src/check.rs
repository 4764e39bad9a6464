//! Small input checks shared by the modules' validators; each module's error converts their
//! findings into its own variant (with its own message).

/// A slice does not have the length it must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LengthMismatch {
    /// Which argument or field.
    pub(crate) what: &'static str,
    /// The length it must have.
    pub(crate) expected: usize,
    /// The length it has.
    pub(crate) got: usize,
}

/// `Ok` if `got == expected`, else the [`LengthMismatch`] naming `what`.
pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    got: usize,
) -> Result<(), LengthMismatch> {
    if got == expected {
        Ok(())
    } else {
        Err(LengthMismatch {
            what,
            expected,
            got,
        })
    }
}
