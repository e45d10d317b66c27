//! The few MPI calls lammps-dem makes itself (Open MPI, the library LAMMPS is built with):
//! its rank, broadcasts of rank 0's commands and sums over the ranks. On one process without
//! `mpirun` they are the identity.

#![allow(unsafe_code)]

use std::ffi::{c_int, c_void};

// The MPI LAMMPS is built with (Debian: Open MPI).
#[link(name = "mpi")]
unsafe extern "C" {
    fn MPI_Initialized(flag: *mut c_int) -> c_int;
    fn MPI_Init(argc: *mut c_int, argv: *mut *mut *mut std::ffi::c_char) -> c_int;
    fn MPI_Comm_rank(comm: *mut c_void, rank: *mut c_int) -> c_int;
    fn MPI_Comm_size(comm: *mut c_void, size: *mut c_int) -> c_int;
    fn MPI_Bcast(
        buf: *mut c_void,
        count: c_int,
        datatype: *mut c_void,
        root: c_int,
        comm: *mut c_void,
    ) -> c_int;
    fn MPI_Allreduce(
        send: *const c_void,
        recv: *mut c_void,
        count: c_int,
        datatype: *mut c_void,
        op: *mut c_void,
        comm: *mut c_void,
    ) -> c_int;
    static mut ompi_mpi_comm_world: u8;
    static mut ompi_mpi_double: u8;
    static mut ompi_mpi_byte: u8;
    static mut ompi_mpi_op_sum: u8;
}

/// Open MPI's `MPI_IN_PLACE`.
const IN_PLACE: *const c_void = std::ptr::without_provenance(1);

fn world() -> *mut c_void {
    (&raw mut ompi_mpi_comm_world).cast()
}

/// Whether this process was started by `mpirun` (Open MPI sets the world size).
pub fn launched() -> bool {
    std::env::var_os("OMPI_COMM_WORLD_SIZE").is_some()
}

/// Initialise MPI if it is not yet (LAMMPS then uses it as it is).
pub fn init() {
    let mut flag = 0;
    // SAFETY: plain MPI calls with valid out-pointers; null argc/argv is allowed.
    unsafe {
        MPI_Initialized(&mut flag);
        if flag == 0 {
            MPI_Init(std::ptr::null_mut(), std::ptr::null_mut());
        }
    }
}

/// This process's rank and the number of ranks (0 and 1 when MPI is not initialised).
pub fn rank_size() -> (usize, usize) {
    let mut flag = 0;
    let (mut rank, mut size) = (0, 1);
    // SAFETY: as in `init`.
    unsafe {
        MPI_Initialized(&mut flag);
        if flag != 0 {
            MPI_Comm_rank(world(), &mut rank);
            MPI_Comm_size(world(), &mut size);
        }
    }
    (rank as usize, size as usize)
}

/// Broadcast rank 0's bytes to every rank (the others' `bytes` are replaced).
pub fn broadcast(bytes: &mut Vec<u8>) {
    if rank_size().1 == 1 {
        return;
    }
    let mut len = [bytes.len() as f64];
    // SAFETY: one double, then `len` bytes in a buffer resized to hold them.
    unsafe {
        MPI_Bcast(
            len.as_mut_ptr().cast(),
            1,
            (&raw mut ompi_mpi_double).cast(),
            0,
            world(),
        );
        bytes.resize(len[0] as usize, 0);
        MPI_Bcast(
            bytes.as_mut_ptr().cast(),
            bytes.len() as c_int,
            (&raw mut ompi_mpi_byte).cast(),
            0,
            world(),
        );
    }
}

/// Replace `values` by their sums over the ranks (every rank calls this in the same order).
pub fn sum(values: &mut [f64]) {
    if values.is_empty() || rank_size().1 == 1 {
        return;
    }
    // SAFETY: an in-place reduction of `values.len()` doubles.
    unsafe {
        MPI_Allreduce(
            IN_PLACE,
            values.as_mut_ptr().cast(),
            values.len() as c_int,
            (&raw mut ompi_mpi_double).cast(),
            (&raw mut ompi_mpi_op_sum).cast(),
            world(),
        );
    }
}
