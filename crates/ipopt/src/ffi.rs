//! Minimal raw FFI to IPOPT's C interface (`coin/IpStdCInterface.h`, IPOPT 3.11).
//!
//! Hand-written from the 3.11.9 header; only what the safe layer uses.

#![allow(non_camel_case_types)]

use std::os::raw::{c_char, c_int, c_void};

pub type Number = f64;
pub type Index = c_int;
pub type Int = c_int;
/// IPOPT 3.11's `Bool` is an int; 3.14 made it C's `bool`.
#[cfg(not(feature = "ipopt-src"))]
pub type Bool = c_int;
#[cfg(feature = "ipopt-src")]
pub type Bool = bool;
pub type UserDataPtr = *mut c_void;

#[cfg(not(feature = "ipopt-src"))]
pub const TRUE: Bool = 1;
#[cfg(not(feature = "ipopt-src"))]
pub const FALSE: Bool = 0;
#[cfg(feature = "ipopt-src")]
pub const TRUE: Bool = true;
#[cfg(feature = "ipopt-src")]
pub const FALSE: Bool = false;

/// Opaque `struct IpoptProblemInfo`.
#[repr(C)]
pub struct IpoptProblemInfo {
    _private: [u8; 0],
}
pub type IpoptProblem = *mut IpoptProblemInfo;

pub type Eval_F_CB = extern "C" fn(n: Index, x: *mut Number, new_x: Bool, obj_value: *mut Number, user_data: UserDataPtr) -> Bool;
pub type Eval_Grad_F_CB = extern "C" fn(n: Index, x: *mut Number, new_x: Bool, grad_f: *mut Number, user_data: UserDataPtr) -> Bool;
pub type Eval_G_CB = extern "C" fn(n: Index, x: *mut Number, new_x: Bool, m: Index, g: *mut Number, user_data: UserDataPtr) -> Bool;
pub type Eval_Jac_G_CB = extern "C" fn(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    m: Index,
    nele_jac: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool;
pub type Eval_H_CB = extern "C" fn(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_factor: Number,
    m: Index,
    lambda: *mut Number,
    new_lambda: Bool,
    nele_hess: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool;
/// `alg_mod`: 0 regular, 1 restoration phase.
pub type Intermediate_CB = extern "C" fn(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    mu: Number,
    d_norm: Number,
    regularization_size: Number,
    alpha_du: Number,
    alpha_pr: Number,
    ls_trials: Index,
    user_data: UserDataPtr,
) -> Bool;

// `enum ApplicationReturnStatus` is a C enum (int-sized); received as c_int and mapped in `status.rs`.
pub type ApplicationReturnStatus = c_int;

extern "C" {
    #[allow(clippy::too_many_arguments)]
    pub fn CreateIpoptProblem(
        n: Index,
        x_L: *mut Number,
        x_U: *mut Number,
        m: Index,
        g_L: *mut Number,
        g_U: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: Eval_F_CB,
        eval_g: Eval_G_CB,
        eval_grad_f: Eval_Grad_F_CB,
        eval_jac_g: Eval_Jac_G_CB,
        eval_h: Eval_H_CB,
    ) -> IpoptProblem;

    pub fn FreeIpoptProblem(ipopt_problem: IpoptProblem);

    pub fn AddIpoptStrOption(ipopt_problem: IpoptProblem, keyword: *mut c_char, val: *mut c_char) -> Bool;
    pub fn AddIpoptNumOption(ipopt_problem: IpoptProblem, keyword: *mut c_char, val: Number) -> Bool;
    pub fn AddIpoptIntOption(ipopt_problem: IpoptProblem, keyword: *mut c_char, val: Int) -> Bool;
    pub fn OpenIpoptOutputFile(ipopt_problem: IpoptProblem, file_name: *mut c_char, print_level: Int) -> Bool;
    pub fn SetIpoptProblemScaling(ipopt_problem: IpoptProblem, obj_scaling: Number, x_scaling: *mut Number, g_scaling: *mut Number)
        -> Bool;
    pub fn SetIntermediateCallback(ipopt_problem: IpoptProblem, intermediate_cb: Option<Intermediate_CB>) -> Bool;

    #[allow(clippy::too_many_arguments)]
    pub fn IpoptSolve(
        ipopt_problem: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_L: *mut Number,
        mult_x_U: *mut Number,
        user_data: UserDataPtr,
    ) -> ApplicationReturnStatus;
}
