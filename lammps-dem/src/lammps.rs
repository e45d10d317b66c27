//! The few calls of LAMMPS's C library interface (`lammps/library.h`, 7 Jan 2022) this crate
//! uses, declared by hand, and a handle that closes the instance when dropped.
//!
//! The Debian build has no C++ exceptions (`lammps_config_has_exceptions() == 0`): a LAMMPS error
//! prints to its log and ends the process. Everything that can be checked is checked before a
//! command is sent (`translate`); what remains (a LAMMPS failure mid-run) ends the participant,
//! which the coordinator reports as a participant death.

#![allow(unsafe_code)]

use std::ffi::{CString, c_char, c_int, c_void};

/// `tagint` of a `LAMMPS_SMALLBIG` build (Debian's): atom ids are `int`.
pub type Tag = c_int;

/// `FixExternalFnPtr` of a `LAMMPS_SMALLBIG` build: `(ptr, timestep, nlocal, ids, x, fexternal)`.
pub type Callback = extern "C" fn(*mut c_void, i64, c_int, *mut Tag, *mut *mut f64, *mut *mut f64);

// Debian's `liblammps-dev` puts `liblammps.so` on the default library path.
#[link(name = "lammps")]
unsafe extern "C" {
    fn lammps_open_no_mpi(
        argc: c_int,
        argv: *mut *mut c_char,
        ptr: *mut *mut c_void,
    ) -> *mut c_void;
    fn lammps_close(handle: *mut c_void);
    fn lammps_mpi_finalize();
    fn lammps_command(handle: *mut c_void, cmd: *const c_char) -> *mut c_char;
    fn lammps_commands_string(handle: *mut c_void, s: *const c_char);
    fn lammps_extract_atom(handle: *mut c_void, name: *const c_char) -> *mut c_void;
    fn lammps_extract_global(handle: *mut c_void, name: *const c_char) -> *mut c_void;
    fn lammps_get_natoms(handle: *mut c_void) -> f64;
    fn lammps_create_atoms(
        handle: *mut c_void,
        n: c_int,
        id: *const Tag,
        atype: *const c_int,
        x: *const f64,
        v: *const f64,
        image: *const c_int,
        bexpand: c_int,
    ) -> c_int;
    fn lammps_set_fix_external_callback(
        handle: *mut c_void,
        id: *const c_char,
        func: Callback,
        ptr: *mut c_void,
    );
    fn lammps_config_has_package(name: *const c_char) -> c_int;
}

/// One LAMMPS instance (on `MPI_COMM_WORLD`; this crate runs it on one process).
pub struct Lammps {
    handle: *mut c_void,
}

fn cstr(s: &str) -> CString {
    CString::new(s).expect("LAMMPS commands and names hold no NUL byte")
}

impl Lammps {
    /// Open an instance with the command-line `args` (e.g. `-screen none -log FILE`).
    pub fn open(args: &[&str]) -> Result<Self, String> {
        let mut owned: Vec<CString> = std::iter::once("lammps-dem")
            .chain(args.iter().copied())
            .map(cstr)
            .collect();
        let mut argv: Vec<*mut c_char> = owned.iter_mut().map(|c| c.as_ptr().cast_mut()).collect();
        argv.push(std::ptr::null_mut());
        // SAFETY: argv holds argc valid NUL-terminated strings (kept alive by `owned`) and a
        // final null; LAMMPS copies what it keeps.
        let handle = unsafe {
            lammps_open_no_mpi(
                (argv.len() - 1) as c_int,
                argv.as_mut_ptr(),
                std::ptr::null_mut(),
            )
        };
        if handle.is_null() {
            return Err("LAMMPS could not be opened".into());
        }
        let lmp = Lammps { handle };
        if !has_package("GRANULAR") {
            return Err(
                "this LAMMPS has no GRANULAR package (pair granular, fix wall/gran)".into(),
            );
        }
        Ok(lmp)
    }

    /// Run one command.
    pub fn command(&self, cmd: &str) {
        let c = cstr(cmd);
        // SAFETY: a live handle and a NUL-terminated string.
        unsafe {
            lammps_command(self.handle, c.as_ptr());
        }
    }

    /// Run several commands, one per line.
    pub fn commands(&self, s: &str) {
        let c = cstr(s);
        // SAFETY: as for `command`.
        unsafe { lammps_commands_string(self.handle, c.as_ptr()) }
    }

    /// Total number of atoms.
    pub fn natoms(&self) -> f64 {
        // SAFETY: a live handle.
        unsafe { lammps_get_natoms(self.handle) }
    }

    /// The current step number (`ntimestep`).
    pub fn timestep(&self) -> i64 {
        let name = cstr("ntimestep");
        // SAFETY: `ntimestep` is a `bigint` (int64) of the live instance.
        unsafe { *(lammps_extract_global(self.handle, name.as_ptr()) as *const i64) }
    }

    /// Number of atoms owned by this process.
    pub fn nlocal(&self) -> usize {
        let name = cstr("nlocal");
        // SAFETY: `nlocal` is an `int` of the live instance.
        unsafe { *(lammps_extract_global(self.handle, name.as_ptr()) as *const c_int) as usize }
    }

    /// Create `types.len()` atoms with ids, positions (x, y, z) and velocities; returns how many
    /// were created.
    pub fn create_atoms(&self, ids: &[Tag], types: &[c_int], x: &[f64], v: &[f64]) -> usize {
        let n = ids.len();
        assert!(types.len() == n && x.len() == 3 * n && v.len() == 3 * n);
        // SAFETY: the arrays hold n, n, 3n and 3n values; a null image means image 0.
        unsafe {
            lammps_create_atoms(
                self.handle,
                n as c_int,
                ids.as_ptr(),
                types.as_ptr(),
                x.as_ptr(),
                v.as_ptr(),
                std::ptr::null(),
                1,
            ) as usize
        }
    }

    /// A per-atom array of 3-vectors (`x`, `v`, `f`, `omega`, `torque`): rows of local atoms.
    pub fn vec3(&self, name: &str) -> Rows {
        let c = cstr(name);
        // SAFETY: these names are `double **` arrays of the live instance, valid until atoms
        // are added or removed (re-fetched before every use).
        Rows(unsafe { lammps_extract_atom(self.handle, c.as_ptr()) as *mut *mut f64 })
    }

    /// A per-atom array of scalars (`radius`, `rmass`).
    pub fn scalar(&self, name: &str) -> *mut f64 {
        let c = cstr(name);
        // SAFETY: these names are `double *` arrays of the live instance.
        unsafe { lammps_extract_atom(self.handle, c.as_ptr()) as *mut f64 }
    }

    /// A per-atom array of ints (`type`).
    pub fn ints(&self, name: &str) -> *mut c_int {
        let c = cstr(name);
        // SAFETY: these names are `int *` arrays of the live instance.
        unsafe { lammps_extract_atom(self.handle, c.as_ptr()) as *mut c_int }
    }

    /// The instance behind `handle` (from inside a callback), not closed when dropped.
    pub fn borrowed(handle: *mut c_void) -> std::mem::ManuallyDrop<Lammps> {
        std::mem::ManuallyDrop::new(Lammps { handle })
    }

    /// The atom ids of the local atoms.
    pub fn ids(&self) -> *mut Tag {
        let c = cstr("id");
        // SAFETY: `id` is the `tagint *` array of the live instance.
        unsafe { lammps_extract_atom(self.handle, c.as_ptr()) as *mut Tag }
    }

    /// Set `fix ID external`'s callback; `ptr` must stay valid while the fix can call it.
    pub fn set_callback(&self, fix: &str, func: Callback, ptr: *mut c_void) {
        let c = cstr(fix);
        // SAFETY: a live handle; the caller keeps `ptr` alive as long as this instance.
        unsafe { lammps_set_fix_external_callback(self.handle, c.as_ptr(), func, ptr) }
    }

    /// The raw handle, for the callbacks.
    pub fn raw(&self) -> *mut c_void {
        self.handle
    }
}

impl Drop for Lammps {
    fn drop(&mut self) {
        // SAFETY: the handle is live and dropped once.
        unsafe { lammps_close(self.handle) }
    }
}

/// Whether the linked LAMMPS has package `name`.
pub fn has_package(name: &str) -> bool {
    let c = cstr(name);
    // SAFETY: a NUL-terminated string.
    unsafe { lammps_config_has_package(c.as_ptr()) != 0 }
}

/// Finalize MPI (once, at the end of the process; no instance may be opened after).
pub fn finalize() {
    // SAFETY: called once, after every instance is closed.
    unsafe { lammps_mpi_finalize() }
}

/// The rows of a `double **` per-atom array.
#[derive(Clone, Copy)]
pub struct Rows(pub *mut *mut f64);

impl Rows {
    /// Row `i` (of a local atom), components `k`.
    ///
    /// Callers index only local atoms of an instance that has not reallocated since fetching.
    pub fn get(self, i: usize, k: usize) -> f64 {
        // SAFETY: see above.
        unsafe { *(*self.0.add(i)).add(k) }
    }

    /// Set row `i`, component `k`.
    pub fn set(self, i: usize, k: usize, value: f64) {
        // SAFETY: see `get`.
        unsafe { *(*self.0.add(i)).add(k) = value }
    }
}

/// Read element `i` of a per-atom scalar array (see [`Rows::get`] for the contract).
pub fn at(p: *mut f64, i: usize) -> f64 {
    // SAFETY: see `Rows::get`.
    unsafe { *p.add(i) }
}

/// Write element `i` of a per-atom scalar array.
pub fn set_at(p: *mut f64, i: usize, value: f64) {
    // SAFETY: see `Rows::get`.
    unsafe { *p.add(i) = value }
}

/// Read id `i` of an id array.
pub fn id_at(p: *mut Tag, i: usize) -> Tag {
    // SAFETY: see `Rows::get`.
    unsafe { *p.add(i) }
}
