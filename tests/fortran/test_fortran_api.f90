! The Fortran module beyond the example: a force callback written in Fortran
! (bind(C), passed with c_funloc) against the library's own constant force,
! a callback that stops, an observer that stops, error paths with their
! messages read back in Fortran, scenes, strings and views. Exit status 0 when
! every check holds; a failed check prints what failed and exits with 1.
module fortran_api_callbacks
  use, intrinsic :: iso_c_binding
  use, intrinsic :: ieee_arithmetic, only: ieee_is_nan
  implicit none
  private
  public :: gravity_force, failing_force, stop_observer
contains
  ! adds user_data's 3 doubles (a force) to every bead
  integer(c_int) function gravity_force(t, nbeads, x, f_accum, user_data) bind(C) result(rc)
    real(c_double), value :: t
    integer(c_size_t), value :: nbeads
    real(c_double), intent(in) :: x(3, nbeads)
    real(c_double), intent(inout) :: f_accum(3, nbeads)
    type(c_ptr), value :: user_data
    real(c_double), pointer :: g(:)
    integer(c_size_t) :: n
    call c_f_pointer(user_data, g, [3])
    rc = 0
    if (t < 0 .or. any(ieee_is_nan(x))) rc = -1
    do n = 1, nbeads
      f_accum(:, n) = f_accum(:, n) + g
    end do
  end function gravity_force

  integer(c_int) function failing_force(t, nbeads, x, f_accum, user_data) bind(C) result(rc)
    real(c_double), value :: t
    integer(c_size_t), value :: nbeads
    real(c_double), intent(in) :: x(3, nbeads)
    real(c_double), intent(inout) :: f_accum(3, nbeads)
    type(c_ptr), value :: user_data
    rc = -1
    if (t < 0 .or. c_associated(user_data) .or. ieee_is_nan(x(1, 1))) f_accum = 0
  end function failing_force

  ! asks to stop (> 0) at the third output
  integer(c_int) function stop_observer(sys, t, k, user_data) bind(C) result(rc)
    type(c_ptr), value :: sys
    real(c_double), value :: t
    integer(c_size_t), value :: k
    type(c_ptr), value :: user_data
    rc = 0
    if (k == 2 .and. t >= 0 .and. c_associated(sys) .and. .not. c_associated(user_data)) rc = 1
  end function stop_observer
end module fortran_api_callbacks

program test_fortran_api
  use, intrinsic :: iso_c_binding
  use hydrofiber
  use fortran_api_callbacks
  implicit none
  real(c_double), parameter :: pi = 3.14159265358979323846_c_double
  integer :: nfail = 0

  call test_force_callback()
  call test_errors()
  call test_scene_and_strings()
  call test_observer_stop()
  if (nfail > 0) then
    print '(i0, a)', nfail, ' check(s) failed'
    error stop 1
  end if
  print '(a)', 'fortran api: all checks passed'

contains

  subroutine expect(ok, what)
    logical, intent(in) :: ok
    character(len=*), intent(in) :: what
    if (.not. ok) then
      print '(a)', 'FAILED: ' // what
      nfail = nfail + 1
    end if
  end subroutine expect

  ! two fibers, elastic potentials; the weight either as the library's
  ! constant force or as a Fortran callback
  subroutine make_system(sys, with_callback, g)
    type(c_ptr), intent(out) :: sys
    logical, intent(in) :: with_callback
    real(c_double), intent(in), target :: g(3)
    call expect(hf_system_create(sys) == HF_OK, 'create')
    call expect(hf_system_add_straight_fiber(sys, [0.0_c_double, 0.0_c_double, 0.0_c_double], &
                                             1.92_c_double, 0.0_c_double, 4_c_size_t, 1.01_c_double) == HF_OK, 'fiber 1')
    call expect(hf_system_add_straight_fiber(sys, [0.0_c_double, -4.0_c_double, 0.0_c_double], &
                                             1.92_c_double, 0.0_c_double, 4_c_size_t, 1.01_c_double) == HF_OK, 'fiber 2')
    call expect(hf_system_add_fene(sys, 14.544_c_double, 1.01_c_double, 0.01_c_double) == HF_OK, 'fene')
    call expect(hf_system_add_bending(sys, 0.91809_c_double, 1.01_c_double) == HF_OK, 'bending')
    if (with_callback) then
      call expect(hf_system_set_force_fn(sys, c_funloc(gravity_force), c_loc(g)) == HF_OK, 'set_force_fn')
    else
      call expect(hf_system_add_constant_force(sys, g) == HF_OK, 'constant force')
    end if
  end subroutine make_system

  subroutine test_force_callback()
    real(c_double), target :: g(3) = [0.0_c_double, 0.0_c_double, -0.25_c_double]
    type(c_ptr) :: a, b, mob, sa, sb
    real(c_double) :: fa(3, 8), fb(3, 8), ta, tb
    real(c_double), pointer :: xa(:, :), xb(:, :)
    call make_system(a, .false., g)
    call make_system(b, .true., g)
    xa => hf_positions_view(a)
    call expect(associated(xa), 'positions view')
    call expect(all(shape(xa) == [3, 8]), 'positions view has shape (3, 8)')
    call expect(hf_system_forces(a, 0.0_c_double, xa, fa) == HF_OK, 'forces with constant force')
    call expect(hf_system_forces(b, 0.0_c_double, xa, fb) == HF_OK, 'forces with the Fortran callback')
    call expect(maxval(abs(fa - fb)) <= 1e-15_c_double, 'callback force = constant force')
    call expect(abs(sum(fb(3, :)) + 2) <= 1e-12_c_double, 'total weight is 2')
    ! the same run both ways
    call expect(hf_mobility_create(mob, hf_cstr('rp'), 0.5_c_double, 1 / pi) == HF_OK, 'mobility')
    call expect(hf_stepper_create(sa, hf_cstr('dopri5'), a, mob) == HF_OK, 'stepper a')
    call expect(hf_stepper_create(sb, hf_cstr('dopri5'), b, mob) == HF_OK, 'stepper b')
    ta = 0
    tb = 0
    call expect(hf_stepper_integrate(sa, ta, 5.0_c_double, 1.0_c_double, c_null_funptr, c_null_ptr) == HF_OK, 'run a')
    call expect(hf_stepper_integrate(sb, tb, 5.0_c_double, 1.0_c_double, c_null_funptr, c_null_ptr) == HF_OK, 'run b')
    call expect(hf_stepper_stop_reason(sb) == HF_STOP_TEND, 'stop reason HF_STOP_TEND')
    xa => hf_positions_view(a)
    xb => hf_positions_view(b)
    call expect(abs(ta - 5) <= 0 .and. abs(tb - 5) <= 0, 'both runs reach t = 5')
    call expect(maxval(abs(xa - xb)) <= 1e-12_c_double, 'runs with callback and constant force agree to 1e-12')
    call expect(xb(3, 1) < -0.1_c_double, 'the fibers fell')
    ! a callback that asks to stop
    call expect(hf_system_set_force_fn(b, c_funloc(failing_force), c_null_ptr) == HF_OK, 'set failing callback')
    call expect(hf_system_forces(b, 0.0_c_double, xb, fb) == HF_EUSER, 'callback < 0 gives HF_EUSER')
    call expect(hf_system_set_force_fn(b, c_null_funptr, c_null_ptr) == HF_OK, 'remove callback')
    call expect(hf_system_forces(b, 0.0_c_double, xb, fb) == HF_OK, 'forces without callback')
    call hf_stepper_destroy(sa)
    call hf_stepper_destroy(sb)
    call hf_mobility_destroy(mob)
    call hf_system_destroy(a)
    call hf_system_destroy(b)
    call expect(.not. c_associated(a) .and. .not. c_associated(sa), 'destroy sets handles to c_null_ptr')
    call hf_system_destroy(a)   ! accepted on a null handle
  end subroutine test_force_callback

  subroutine test_errors()
    type(c_ptr) :: sys, mob, st, nul
    character(len=:), allocatable :: msg
    type(c_ptr) :: cmsg
    integer(c_int) :: rc
    call expect(hf_system_create(sys) == HF_OK, 'create')
    rc = hf_system_set_radius(sys, -0.5_c_double)
    call expect(rc == HF_EINVAL, 'negative radius gives HF_EINVAL')
    msg = hf_system_error_message(sys)
    print '(a)', 'message read back in Fortran: "' // msg // '"'
    call expect(index(msg, 'radius') > 0, 'the message names the radius')
    rc = hf_system_last_error(sys, cmsg)
    call expect(rc == HF_EINVAL, 'last_error returns the status')
    call expect(hf_c_string(cmsg) == msg, 'hf_c_string of the out-parameter')
    call expect(abs(hf_system_radius(sys) - 0.5_c_double) <= 0, 'radius unchanged')
    msg = hf_status_string(HF_EINVAL)
    call expect(len(msg) > 0, 'hf_strerror text is not empty')
    call expect(msg /= 'unknown status', 'hf_strerror knows HF_EINVAL')
    call expect(hf_system_set_viscosity(sys, -1.0_c_double) == HF_EINVAL, 'negative viscosity')
    call expect(index(hf_system_error_message(sys), 'viscosity') > 0, 'the message names the viscosity')
    ! a negative radius for the mobility: no handle, status only
    rc = hf_mobility_create(mob, hf_cstr('rp'), -0.5_c_double, 1.0_c_double)
    call expect(rc == HF_EINVAL .and. .not. c_associated(mob), 'mobility with a negative radius')
    rc = hf_mobility_create(mob, hf_cstr('no such model'), 0.5_c_double, 1.0_c_double)
    call expect(rc == HF_EINVAL .and. .not. c_associated(mob), 'unknown mobility model')
    ! a stepper on a system without beads
    call expect(hf_mobility_create(mob, hf_cstr('rp'), 0.5_c_double, 1.0_c_double) == HF_OK, 'mobility')
    rc = hf_stepper_create(st, hf_cstr('rk4'), sys, mob)
    call expect(rc == HF_EINVAL .and. .not. c_associated(st), 'stepper on an empty system')
    ! NULL handles
    nul = c_null_ptr
    rc = hf_system_last_error(nul, cmsg)
    msg = hf_c_string(cmsg)
    call expect(rc == HF_EINVAL, 'last_error(NULL) gives HF_EINVAL')
    call expect(msg == 'NULL handle', 'NULL handle message')
    call expect(hf_system_num_beads(nul) == 0, 'num_beads(NULL) = 0')
    call expect(hf_c_string(c_null_ptr) == '', 'hf_c_string(NULL) is empty')
    call hf_mobility_destroy(mob)
    call hf_system_destroy(sys)
  end subroutine test_errors

  subroutine test_scene_and_strings()
    type(c_ptr) :: sc, sys
    character(kind=c_char) :: buf(64)
    character(len=:), allocatable :: v, msg
    integer :: i
    integer(c_int) :: major, minor, patch
    call expect(hf_scene_create(sc) == HF_OK, 'scene create')
    call expect(hf_scene_parse_string(sc, hf_cstr('k = 12.5' // new_line('a') // 'fiber 4 0 0 0 90 0' // &
                new_line('a')), hf_cstr('inline')) == HF_OK, 'parse a scene string')
    call expect(hf_scene_num_fibers(sc) == 1, 'one fiber')
    call expect(hf_scene_get(sc, hf_cstr('k'), buf, size(buf, kind=c_size_t)) == HF_OK, 'scene_get k')
    v = ''
    do i = 1, size(buf)
      if (buf(i) == c_null_char) exit
      v = v // buf(i)
    end do
    call expect(v == '12.5', 'k reads back as 12.5, got "' // v // '"')
    call expect(hf_scene_get(sc, hf_cstr('k'), buf, 2_c_size_t) == HF_EDIM, 'small buffer gives HF_EDIM')
    call expect(hf_scene_parse_string(sc, hf_cstr('k = abc'), hf_cstr('bad.scene')) == HF_EPARSE, 'bad value')
    msg = hf_scene_error_message(sc)
    call expect(index(msg, 'bad.scene:1') == 1, 'parse message names file and line: "' // msg // '"')
    call expect(hf_scene_set(sc, hf_cstr('mobility'), hf_cstr('rp')) == HF_OK, 'scene_set')
    call expect(hf_scene_build_system(sc, sys) == HF_OK, 'build system')
    call expect(hf_system_num_beads(sys) == 4, 'four beads')
    call hf_system_destroy(sys)
    call hf_scene_destroy(sc)
    call hf_version(major, minor, patch)
    call expect(major == HF_VERSION_MAJOR .and. minor == HF_VERSION_MINOR .and. patch == HF_VERSION_PATCH, &
                'hf_version = header constants')
    call expect(hf_library_version() == HF_VERSION_STRING_H, 'version string = header string')
  end subroutine test_scene_and_strings

  subroutine test_observer_stop()
    type(c_ptr) :: sys, mob, st
    real(c_double) :: t
    call expect(hf_system_create(sys) == HF_OK, 'create')
    call expect(hf_system_add_fiber(sys, 1_c_size_t, [0.0_c_double, 0.0_c_double, 0.0_c_double]) == HF_OK, 'bead')
    call expect(hf_system_add_constant_force(sys, [0.0_c_double, 0.0_c_double, -1.0_c_double]) == HF_OK, 'force')
    ! the system owns radius and viscosity: the evaluator is made with its values
    call expect(hf_mobility_create(mob, hf_cstr('free'), hf_system_radius(sys), hf_system_viscosity(sys)) == HF_OK, &
                'mobility')
    call expect(hf_stepper_create(st, hf_cstr('rk4'), sys, mob) == HF_OK, 'stepper')
    call expect(hf_stepper_set_dt(st, 0.25_c_double) == HF_OK, 'dt')
    t = 0
    call expect(hf_stepper_integrate(st, t, 10.0_c_double, 1.0_c_double, c_funloc(stop_observer), c_null_ptr) &
                == HF_OK, 'integrate with a stopping observer')
    call expect(hf_stepper_stop_reason(st) == HF_STOP_OBSERVER, 'stop reason HF_STOP_OBSERVER')
    call expect(abs(t - 2) < 1e-12_c_double, 'stopped at t = 2')
    call hf_stepper_destroy(st)
    call hf_mobility_destroy(mob)
    call hf_system_destroy(sys)
  end subroutine test_observer_stop

end program test_fortran_api
