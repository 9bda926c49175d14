!> Fortran 2008 bindings of libhydrofiber through ISO_C_BINDING.
!>
!> The interfaces of every C function (hydrofiber_interfaces.inc) and the
!> status and other integer constants (hydrofiber_constants.inc) are generated
!> from the C headers by lib/fortran/gen_interfaces.awk when the library is
!> built, so that they follow the C API exactly; this file adds the helpers.
!>
!> Conventions (docs/consumers/fortran.md):
!>  - handles are type(c_ptr): create(out) is intent(out), destroy(h) intent(inout)
!>    and sets h to c_null_ptr; all other calls take the handle by value;
!>  - bead arrays are real(c_double) x(3,*): column n holds bead n, the same
!>    memory as the C library's xyz-interleaved arrays;
!>  - counts and indices are integer(c_size_t), fibers counted from 0 as in C;
!>  - strings passed in end with c_null_char (hf_cstr('rp') does that);
!>  - callbacks are bind(C) procedures passed as c_funloc(proc);
!>  - statuses are integer(c_int): HF_OK, HF_EINVAL, ..., HF_STOP_*;
!>  - hf_c_string(p) turns a C string (e.g. the msg of hf_system_last_error)
!>    into a character(:), allocatable.
module hydrofiber
  use, intrinsic :: iso_c_binding
  implicit none

  include 'hydrofiber_constants.inc'

  interface
    include 'hydrofiber_interfaces.inc'
  end interface

  interface
    function hf_c_strlen_(s) bind(C, name='strlen') result(n)
      import
      type(c_ptr), value :: s
      integer(c_size_t) :: n
    end function hf_c_strlen_
  end interface
  private :: hf_c_strlen_

contains

  !> Copy of a NUL-terminated C string; '' for a NULL pointer.
  function hf_c_string(p) result(s)
    type(c_ptr), intent(in) :: p
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: a(:)
    integer(c_size_t) :: n, i
    if (.not. c_associated(p)) then
      s = ''
      return
    end if
    n = hf_c_strlen_(p)
    allocate(character(len=n) :: s)
    if (n == 0) return
    call c_f_pointer(p, a, [n])
    do i = 1, n
      s(i:i) = a(i)
    end do
  end function hf_c_string

  !> s followed by c_null_char, to pass a Fortran string to the C API.
  pure function hf_cstr(s) result(c)
    character(len=*), intent(in) :: s
    character(kind=c_char, len=len(s) + 1) :: c
    c = s // c_null_char
  end function hf_cstr

  !> Text of a status code (hf_strerror).
  function hf_status_string(status) result(s)
    integer(c_int), intent(in) :: status
    character(len=:), allocatable :: s
    s = hf_c_string(hf_strerror(status))
  end function hf_status_string

  !> Version of the linked library, "MAJOR.MINOR.PATCH".
  function hf_library_version() result(s)
    character(len=:), allocatable :: s
    s = hf_c_string(hf_version_string())
  end function hf_library_version

  !> Message of the last failure on a system ('' when there was none).
  function hf_system_error_message(sys) result(s)
    type(c_ptr), intent(in) :: sys
    character(len=:), allocatable :: s
    type(c_ptr) :: msg
    integer(c_int) :: rc
    msg = c_null_ptr
    rc = hf_system_last_error(sys, msg)
    s = hf_c_string(msg)
  end function hf_system_error_message

  !> Message of the last failure on a mobility evaluator.
  function hf_mobility_error_message(mob) result(s)
    type(c_ptr), intent(in) :: mob
    character(len=:), allocatable :: s
    type(c_ptr) :: msg
    integer(c_int) :: rc
    msg = c_null_ptr
    rc = hf_mobility_last_error(mob, msg)
    s = hf_c_string(msg)
  end function hf_mobility_error_message

  !> Message of the last failure on a stepper.
  function hf_stepper_error_message(st) result(s)
    type(c_ptr), intent(in) :: st
    character(len=:), allocatable :: s
    type(c_ptr) :: msg
    integer(c_int) :: rc
    msg = c_null_ptr
    rc = hf_stepper_last_error(st, msg)
    s = hf_c_string(msg)
  end function hf_stepper_error_message

  !> Message of the last failure on a scene ("FILE:LINE: ..." for parse errors).
  function hf_scene_error_message(sc) result(s)
    type(c_ptr), intent(in) :: sc
    character(len=:), allocatable :: s
    type(c_ptr) :: msg
    integer(c_int) :: rc
    msg = c_null_ptr
    rc = hf_scene_last_error(sc, msg)
    s = hf_c_string(msg)
  end function hf_scene_error_message

  !> The bead centres of a system as a Fortran view x(3, M) (no copy; valid
  !> until the system's beads change). Unassociated for an empty system.
  function hf_positions_view(sys) result(x)
    type(c_ptr), intent(in) :: sys
    real(c_double), pointer :: x(:, :)
    type(c_ptr) :: p
    integer(c_size_t) :: m
    nullify(x)
    p = hf_system_positions(sys)
    m = hf_system_num_beads(sys)
    if (.not. c_associated(p) .or. m == 0) return
    call c_f_pointer(p, x, [3_c_size_t, m])
  end function hf_positions_view

end module hydrofiber
