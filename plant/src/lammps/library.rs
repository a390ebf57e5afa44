//! LAMMPS's C library interface (`library.h`), loaded at run time.
//!
//! LAMMPS is GPL-2.0; this crate is MIT/Apache-2.0. Nothing here links it: the shared library
//! (Debian's `liblammps.so.0`, package liblammps0) is opened with `dlopen` the first time a
//! LAMMPS plant is made, and the functions are looked up by name. A binary built from this
//! crate stays MIT/Apache-2.0; one that linked liblammps would be a combined work under the
//! GPL-2.0. The signatures are those of LAMMPS 29Sep2021 (`src/library.h`), declared by hand.

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// An open LAMMPS instance (`void *handle` in library.h).
pub(crate) type Handle = *mut c_void;

/// `LMP_STYLE_GLOBAL` of library.h.
pub(crate) const STYLE_GLOBAL: c_int = 0;
/// `LMP_TYPE_VECTOR` of library.h.
pub(crate) const TYPE_VECTOR: c_int = 1;

/// The functions the plant calls, resolved from the loaded library.
pub(crate) struct Api {
    pub open_no_mpi: unsafe extern "C" fn(c_int, *mut *mut c_char, *mut Handle) -> Handle,
    pub close: unsafe extern "C" fn(Handle),
    pub mpi_finalize: unsafe extern "C" fn(),
    pub command: unsafe extern "C" fn(Handle, *const c_char) -> *mut c_char,
    pub commands_string: unsafe extern "C" fn(Handle, *const c_char),
    pub file: unsafe extern "C" fn(Handle, *const c_char),
    pub extract_setting: unsafe extern "C" fn(Handle, *const c_char) -> c_int,
    pub extract_global: unsafe extern "C" fn(Handle, *const c_char) -> *mut c_void,
    pub extract_compute: unsafe extern "C" fn(Handle, *const c_char, c_int, c_int) -> *mut c_void,
    pub has_id: unsafe extern "C" fn(Handle, *const c_char, *const c_char) -> c_int,
    pub version: unsafe extern "C" fn(Handle) -> c_int,
    /// Kept open for the life of the process: the function pointers above point into it.
    _library: libloading::Library,
}

/// Where the library is looked for, in order: `$PERISTALSIS_LIBLAMMPS`, Debian's soname, the
/// symlink scripts/install-lammps.sh makes, and the multiarch paths.
fn candidates() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("PERISTALSIS_LIBLAMMPS") {
        out.push(PathBuf::from(p));
    }
    out.push(PathBuf::from("liblammps.so.0"));
    out.push(PathBuf::from(super::DEFAULT_LIBDIR).join("liblammps.so"));
    out.push(PathBuf::from("/usr/lib/x86_64-linux-gnu/liblammps.so.0"));
    out.push(PathBuf::from("/usr/lib/aarch64-linux-gnu/liblammps.so.0"));
    out
}

#[cfg(unix)]
fn open_library(path: &std::path::Path) -> Result<libloading::Library, libloading::Error> {
    // RTLD_GLOBAL: Open MPI, which liblammps links, dlopens its own components, and they
    // need libmpi's symbols in the global namespace.
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading liblammps runs its (and Open MPI's) initialisers, which have no
    // preconditions on the caller.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map(Into::into)
}

#[cfg(not(unix))]
fn open_library(path: &std::path::Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: as above.
    unsafe { libloading::Library::new(path) }
}

/// Why the LAMMPS library could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// No candidate opened: each path tried, with why (several, so listed, not one source).
    #[error(
        "no LAMMPS library could be opened (tried {})",
        tried.iter().map(|(path, e)| format!("{}: {e}", path.display())).collect::<Vec<_>>().join("; ")
    )]
    NotFound { tried: Vec<(PathBuf, libloading::Error)> },
    /// A library opened, but a function the plant calls is missing from it.
    #[error("{}: not LAMMPS's C library as the plant declares it", path.display())]
    Symbol {
        path: PathBuf,
        #[source]
        source: libloading::Error,
    },
}

/// A text for LAMMPS that holds a NUL byte (LAMMPS commands never do).
#[derive(Debug, thiserror::Error)]
#[error("a NUL byte in `{}`", text.escape_debug())]
pub struct NulInText {
    text: String,
    #[source]
    source: std::ffi::NulError,
}

impl Api {
    fn load() -> Result<Api, LibraryError> {
        let mut tried = Vec::new();
        for path in candidates() {
            match open_library(&path) {
                Ok(library) => {
                    return Api::resolve(library).map_err(|source| LibraryError::Symbol { path, source })
                }
                Err(e) => tried.push((path, e)),
            }
        }
        Err(LibraryError::NotFound { tried })
    }

    fn resolve(library: libloading::Library) -> Result<Api, libloading::Error> {
        // SAFETY: each symbol is declared with its C signature from LAMMPS's library.h.
        unsafe {
            Ok(Api {
                open_no_mpi: *library.get(b"lammps_open_no_mpi\0")?,
                close: *library.get(b"lammps_close\0")?,
                mpi_finalize: *library.get(b"lammps_mpi_finalize\0")?,
                command: *library.get(b"lammps_command\0")?,
                commands_string: *library.get(b"lammps_commands_string\0")?,
                file: *library.get(b"lammps_file\0")?,
                extract_setting: *library.get(b"lammps_extract_setting\0")?,
                extract_global: *library.get(b"lammps_extract_global\0")?,
                extract_compute: *library.get(b"lammps_extract_compute\0")?,
                has_id: *library.get(b"lammps_has_id\0")?,
                version: *library.get(b"lammps_version\0")?,
                _library: library,
            })
        }
    }
}

/// The process's LAMMPS library, loaded on first use.
pub(crate) fn api() -> Result<&'static Api, &'static LibraryError> {
    static API: OnceLock<Result<Api, LibraryError>> = OnceLock::new();
    API.get_or_init(Api::load).as_ref()
}

/// Whether the LAMMPS library can be loaded (for tests that skip without it).
pub fn library_available() -> bool {
    api().is_ok()
}

/// A C string of `text`; LAMMPS commands never hold NUL, so one is an error naming the text.
pub(crate) fn c_string(text: &str) -> Result<CString, NulInText> {
    CString::new(text).map_err(|source| NulInText { text: text.to_string(), source })
}

/// Set once an instance was opened, so [`finalize_mpi`] knows MPI was started.
pub(crate) static OPENED: AtomicBool = AtomicBool::new(false);

/// Ends MPI (`lammps_mpi_finalize`) once every LAMMPS plant is dropped; call it last, at the end
/// of a process that made one (under `mpirun`, Open MPI reports a rank that exits without it).
/// Nothing happens when no instance was ever opened, or on a second call. MPI cannot start
/// again after it.
pub fn finalize_mpi() {
    static DONE: AtomicBool = AtomicBool::new(false);
    if OPENED.load(Ordering::SeqCst) && !DONE.swap(true, Ordering::SeqCst) {
        if let Ok(api) = api() {
            // SAFETY: the caller's contract: no instance is open any more.
            unsafe { (api.mpi_finalize)() }
        }
    }
}
