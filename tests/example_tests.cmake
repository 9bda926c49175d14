# The example programs of examples/ (hf-paper, hf-bench), driven as a user would.
hf_add_unit_test(example_programs test_example_programs.c LABELS examples)
target_compile_definitions(test_example_programs PRIVATE HF_PAPER="$<TARGET_FILE:hf_paper>"
                           HF_BENCH="$<TARGET_FILE:hf_bench>")
add_dependencies(test_example_programs hf_paper hf_bench)

# hf-bench steppers --quick (rp, t_end 50, about a second): the page and
# the data are written, the reference is checked, and dopri5's errors against the
# reference fall strictly as its tolerance tightens (1e-4, 1e-6, 1e-8).
add_test(NAME example_bench_steppers_quick COMMAND sh -c "rm -rf bench-steppers-quick && mkdir bench-steppers-quick && \"$0\" steppers --quick --no-plot --out bench-steppers-quick && grep -q '^## Recommendation' bench-steppers-quick/accuracy-steppers.md && awk '$1 == \"rp\" && $4 == \"refcheck\" { ref = ($7 == \"ok\" && $8 < 1e-9) } $1 == \"rp\" && $2 == \"dopri5\" && $4 == \"run\" && $20 == 0 { if ($7 != \"ok\" || (n > 0 && !($8 < prev))) bad = 1; prev = $8; n++ } END { if (!ref || bad || n < 3) { print \"dopri5 errors do not fall with rtol, or the reference is off\"; exit 1 } }' bench-steppers-quick/accuracy-steppers.dat" $<TARGET_FILE:hf_bench>)
set_tests_properties(example_bench_steppers_quick PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "examples" TIMEOUT 120)

