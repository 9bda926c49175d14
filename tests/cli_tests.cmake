# The command-line tool, driven as a user would (through a shell), and its
# positions reader directly.
hf_add_unit_test(cli test_cli.c)
target_compile_definitions(test_cli PRIVATE HF_CLI="$<TARGET_FILE:hydrofiber_cli>")
target_link_libraries(test_cli PRIVATE hf_cli_support)
add_dependencies(test_cli hydrofiber_cli)

# hydrofiber bench steppers --quick (rp, t_end 50, about a second): the page and
# the data are written, the reference is checked, and dopri5's errors against the
# reference fall strictly as its tolerance tightens (1e-4, 1e-6, 1e-8).
add_test(NAME cli_bench_steppers_quick COMMAND sh -c "rm -rf bench-steppers-quick && mkdir bench-steppers-quick && \"$0\" bench steppers --quick --no-plot --out bench-steppers-quick && grep -q '^## Recommendation' bench-steppers-quick/accuracy-steppers.md && awk '$1 == \"rp\" && $4 == \"refcheck\" { ref = ($7 == \"ok\" && $8 < 1e-9) } $1 == \"rp\" && $2 == \"dopri5\" && $4 == \"run\" && $20 == 0 { if ($7 != \"ok\" || (n > 0 && !($8 < prev))) bad = 1; prev = $8; n++ } END { if (!ref || bad || n < 3) { print \"dopri5 errors do not fall with rtol, or the reference is off\"; exit 1 } }' bench-steppers-quick/accuracy-steppers.dat" $<TARGET_FILE:hydrofiber_cli>)
set_tests_properties(cli_bench_steppers_quick PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "cli" TIMEOUT 120)

# hydrofiber run --checkpoint-every / --resume: killed with SIGKILL after a
# checkpoint, resumed, the outputs byte-identical to an uninterrupted run.
hf_add_unit_test(cli_checkpoint test_cli_checkpoint.c LABELS cli)
target_compile_definitions(test_cli_checkpoint PRIVATE HF_CLI="$<TARGET_FILE:hydrofiber_cli>")
add_dependencies(test_cli_checkpoint hydrofiber_cli)

# hydrofiber demo's figures: symbols, the model in the titles, coinciding curves
# marked, gnuplot without a shell (an output folder with a space and a quote).
add_test(NAME cli_demo_figures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_figures.sh $<TARGET_FILE:hydrofiber_cli>)
set_tests_properties(cli_demo_figures PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "cli" TIMEOUT 120 SKIP_RETURN_CODE 77)
