//! What both C interfaces (FMI 2.0 here, FMI 3.0 in `clunk-fmi3`) do alike at
//! the boundary: the set of live handles each call is checked against, slices
//! and strings from an importer's pointers, and a caught panic's message.

use std::any::Any;
use std::collections::BTreeMap;
use std::ffi::{CStr, c_char};
use std::sync::{Mutex, MutexGuard};

/// What a live address is: an instance, or an FMU state of the instance that
/// created it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handle {
    Instance,
    State { owner: usize },
}

/// Addresses of live instances and FMU states and what each one is. Lets every
/// call reject a dangling, foreign or already-freed handle, or a handle of the
/// wrong kind, instead of dereferencing it. It holds only addresses. One
/// shared library exports one model, so every live instance is of that model;
/// each interface keeps its own set, so a handle of one is refused by the other.
pub struct LiveHandles(Mutex<BTreeMap<usize, Handle>>);

impl LiveHandles {
    pub const fn new() -> Self {
        LiveHandles(Mutex::new(BTreeMap::new()))
    }

    pub fn lock(&self) -> MutexGuard<'_, BTreeMap<usize, Handle>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn is_instance<T>(&self, c: *mut T) -> bool {
        !c.is_null() && self.lock().get(&(c as usize)) == Some(&Handle::Instance)
    }

    pub fn is_state_of<S, T>(&self, s: *mut S, c: *mut T) -> bool {
        !s.is_null() && self.lock().get(&(s as usize)) == Some(&Handle::State { owner: c as usize })
    }
}

impl Default for LiveHandles {
    fn default() -> Self {
        Self::new()
    }
}

/// A slice from an importer's pointer and length; null is fine only for length 0.
///
/// # Safety
/// A non-null `p` points to `n` valid elements.
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer with length {n}"));
    }
    // SAFETY: the importer promises `n` valid elements behind a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As for [`slice`], and nothing else refers to the elements meanwhile.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer with length {n}"));
    }
    // SAFETY: as in `slice`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// A non-null `p` is a NUL-terminated C string.
pub unsafe fn c_string(p: *const c_char) -> Option<String> {
    // SAFETY: as the caller promises.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// The message a panic carried, if it is text.
pub fn panic_message(panic: &(dyn Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}
