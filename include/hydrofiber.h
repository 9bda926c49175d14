/**
 * @file hydrofiber.h
 * @brief Umbrella header of libhydrofiber: elastic fibers of spherical beads
 * settling in Stokes flow with hydrodynamic interactions.
 *
 * Order of use: create a system (system.h), add fibers and potentials
 * (potential.h), create a mobility evaluator (mobility.h) and a stepper
 * (stepper.h) — or plug in your own (evaluator.h, hf_system_add_potential()) —
 * integrate, read observables (observables.h); or describe all
 * of it in a scene file and run it (scene.h).
 */
#ifndef HYDROFIBER_H
#define HYDROFIBER_H

#include "hydrofiber/version.h"
#include "hydrofiber/export.h"
#include "hydrofiber/common.h"
#include "hydrofiber/system.h"
#include "hydrofiber/potential.h"
#include "hydrofiber/mobility.h"
#include "hydrofiber/evaluator.h"
#include "hydrofiber/stepper.h"
#include "hydrofiber/observables.h"
#include "hydrofiber/scene.h"

#endif
