! Scene S1 of the paper from Fortran: two straight fibers of 4 beads, settling
! side by side, integrated by dopri5 with the Rotne-Prager-Yamakawa mobility.
! A Fortran observer (bind(C), passed with c_funloc) prints, at every output
! time, one line:
!   k t xc1 yc1 zc1 xc2 yc2 zc2 theta1 phi1 theta2 phi2 thetat1 thetat2 dH dZ dend
! (angles in radians). Usage: example_fortran_s1 [T_END [DT_OUT]]  (default 20 1)
module s1_observer
  use, intrinsic :: iso_c_binding
  use hydrofiber
  implicit none
  private
  public :: print_observables
contains
  integer(c_int) function print_observables(sys, t, k, user_data) bind(C) result(rc)
    type(c_ptr), value :: sys
    real(c_double), value :: t
    integer(c_size_t), value :: k
    type(c_ptr), value :: user_data
    real(c_double) :: c1(3), c2(3), th(2), ph(2), tt(2), dh, dz, dth, dend
    integer(c_size_t) :: i
    integer(c_int), pointer :: ncalls
    call c_f_pointer(user_data, ncalls)   ! user_data: c_loc of the caller's counter
    ncalls = ncalls + 1
    rc = 0
    rc = ior(rc, hf_fiber_centre(sys, 0_c_size_t, c1))
    rc = ior(rc, hf_fiber_centre(sys, 1_c_size_t, c2))
    do i = 1, 2
      rc = ior(rc, hf_fiber_angles(sys, i - 1, th(i), ph(i)))
      rc = ior(rc, hf_fiber_theta_tilde(sys, i - 1, tt(i)))
    end do
    rc = ior(rc, hf_pair_separation(sys, 0_c_size_t, 1_c_size_t, dh, dz, dth))
    rc = ior(rc, hf_pair_end_distance(sys, 0_c_size_t, 1_c_size_t, dend))
    if (rc /= 0) then
      rc = -1   ! stop the run: hf_stepper_integrate returns HF_EUSER
      return
    end if
    write (*, '(i0, 16(1x, es24.16e3))') k, t, c1, c2, th(1), ph(1), th(2), ph(2), tt, dh, dz, dend
  end function print_observables
end module s1_observer

program s1
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: error_unit
  use hydrofiber
  use s1_observer
  implicit none
  real(c_double), parameter :: pi = 3.14159265358979323846_c_double
  real(c_double), parameter :: deg = pi / 180
  type(c_ptr) :: sys, mob, st
  real(c_double) :: t, t_end, dt_out
  character(len=64) :: arg
  integer(c_int) :: rc
  integer(c_int), target :: ncalls = 0

  t_end = 20
  dt_out = 1
  if (command_argument_count() >= 1) then
    call get_command_argument(1, arg)
    read (arg, *) t_end
  end if
  if (command_argument_count() >= 2) then
    call get_command_argument(2, arg)
    read (arg, *) dt_out
  end if

  rc = hf_system_create(sys)
  call check(rc, 'hf_system_create')
  call check(hf_system_set_radius(sys, 0.5_c_double), 'set_radius')
  call check(hf_system_set_viscosity(sys, 1 / pi), 'set_viscosity')
  call check(hf_system_add_straight_fiber(sys, [0.0_c_double, 0.0_c_double, 0.0_c_double], &
                                          110 * deg, 0.0_c_double, 4_c_size_t, 1.01_c_double), 'fiber 1')
  call check(hf_system_add_straight_fiber(sys, [0.0_c_double, -4.0_c_double, 0.0_c_double], &
                                          110 * deg, 0.0_c_double, 4_c_size_t, 1.01_c_double), 'fiber 2')
  call check(hf_system_add_fene(sys, 14.544_c_double, 1.01_c_double, 0.01_c_double), 'fene')
  call check(hf_system_add_bending(sys, 0.91809_c_double, 1.01_c_double), 'bending')
  call check(hf_system_add_constant_force(sys, [0.0_c_double, 0.0_c_double, -0.25_c_double]), 'gravity')
  call check(hf_mobility_create(mob, hf_cstr('rp'), 0.5_c_double, 1 / pi), 'mobility')
  call check(hf_stepper_create(st, hf_cstr('dopri5'), sys, mob), 'stepper')
  call check(hf_stepper_set_tolerances(st, 1e-8_c_double, 1e-10_c_double), 'tolerances')

  t = 0
  rc = hf_stepper_integrate(st, t, t_end, dt_out, c_funloc(print_observables), c_loc(ncalls))
  if (rc /= HF_OK) then
    write (error_unit, '(a)') 'integrate: ' // hf_status_string(rc) // ': ' // hf_stepper_error_message(st)
    error stop 1
  end if
  write (error_unit, '(a, i0, a, i0, a, i0, a)') 'S1: ', hf_stepper_num_steps(st), ' steps, ', &
    hf_stepper_num_rejected(st), ' rejected, ', ncalls, ' outputs'
  call hf_stepper_destroy(st)
  call hf_mobility_destroy(mob)
  call hf_system_destroy(sys)
  if (c_associated(sys) .or. c_associated(mob) .or. c_associated(st)) error stop 'destroy did not reset'

contains

  subroutine check(status, what)
    integer(c_int), intent(in) :: status
    character(len=*), intent(in) :: what
    if (status /= HF_OK) then
      write (error_unit, '(a)') what // ': ' // hf_status_string(status) // ': ' // hf_system_error_message(sys)
      error stop 1
    end if
  end subroutine check

end program s1
