find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(kairos_unit_tests
  test_graph.cpp
  test_critic_policy_cost.cpp
  test_two_power.cpp
  test_trig.cpp
  test_learning.cpp
  test_scenario.cpp
  test_simulation.cpp
  test_telemetry.cpp
  test_certified_learning.cpp
  test_policy_iteration.cpp
  test_summary_oracles.cpp
  test_faults.cpp
  test_security.cpp
  test_step_protocol.cpp
  test_leader.cpp
  test_launcher.cpp
  test_batch.cpp
  test_transient_plan.cpp
  test_ring_buffer.cpp
  test_recording.cpp
  test_background_file.cpp
  test_thread_id.cpp
  test_send_timeout.cpp
)
target_link_libraries(kairos_unit_tests PRIVATE kairos_sim_core kairos_security kairos_launch kairos_recording GTest::gtest_main kairos_warnings
                                                kairos_cold_code)
target_compile_definitions(kairos_unit_tests PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
# The headers every test file parses (about a third of its compile time), once.
target_precompile_headers(kairos_unit_tests PRIVATE <gtest/gtest.h> <Eigen/Dense> <nlohmann/json.hpp>)
gtest_discover_tests(kairos_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Heap allocations per step: a binary of its own, since it interposes malloc.
add_executable(kairos_allocation_tests test_allocations.cpp)
target_link_libraries(kairos_allocation_tests PRIVATE kairos_sim_core kairos_allocation_counter GTest::gtest_main kairos_warnings)
target_compile_definitions(kairos_allocation_tests PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
gtest_discover_tests(kairos_allocation_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The transport adapter's QoS against real Fast DDS participants (two in one
# process, UDP on 127.0.0.1): a binary of its own, on a domain of its own.
add_executable(kairos_transport_tests test_stream_writer.cpp)
target_link_libraries(kairos_transport_tests PRIVATE kairos_dds GTest::gtest kairos_warnings)
target_compile_definitions(kairos_transport_tests PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
add_test(NAME dds.stream_writer_holds_back COMMAND kairos_transport_tests --domain 37)
set_tests_properties(dds.stream_writer_holds_back PROPERTIES TIMEOUT 120)

# Command-line behaviour of the tools.
set(SCN ${KAIROS_SOURCE_DIR}/deploy/scenarios)
add_test(NAME cli.sim_baseline_sweep_meets_deadline
  COMMAND kairos-sim --scenario ${SCN}/paper-baseline.yaml --sweep 0.5,1,1.5,2,2.5
          --out ${CMAKE_CURRENT_BINARY_DIR}/runs/baseline --require-deadline --no-plots -q)
# One run with its figures: every PNG the paper's Section VI shows.
add_test(NAME cli.sim_writes_the_run_directory
  COMMAND sh -c "rm -rf ${CMAKE_CURRENT_BINARY_DIR}/runs/one && $<TARGET_FILE:kairos-sim> --scenario ${SCN}/paper-baseline.yaml --scale 1 --out ${CMAKE_CURRENT_BINARY_DIR}/runs/one -q && cd ${CMAKE_CURRENT_BINARY_DIR}/runs/one && ls scenario.resolved.yaml telemetry.csv summary.json states.png trajectories.png critic_weights.png formation_errors.png secure_inputs.png fdi_attacks.png disturbances.png chi_norm.png && test $(wc -l < telemetry.csv) -eq 6002")
add_test(NAME cli.sim_bad_override_is_a_clear_error
  COMMAND kairos-sim --scenario ${SCN}/paper.yaml --set learning.gamma1=1.5 --out ${CMAKE_CURRENT_BINARY_DIR}/runs/bad --no-plots)
set_tests_properties(cli.sim_bad_override_is_a_clear_error PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.sim_bad_override_message
  COMMAND sh -c "$<TARGET_FILE:kairos-sim> --scenario ${SCN}/paper.yaml --set learning.gamma1=1.5 --out ${CMAKE_CURRENT_BINARY_DIR}/runs/bad --no-plots 2>&1; test $? -eq 1")
set_tests_properties(cli.sim_bad_override_message PROPERTIES
  PASS_REGULAR_EXPRESSION "bad scenario: .*paper.yaml: learning.gamma1 \\(from --set learning.gamma1=1.5\\): expected 0 < gamma1 < 1")
# --settled-priority is for the clock's followers: the plant and the agents
# refuse it (exit 2) rather than ignore it; the leader takes it.
add_test(NAME cli.settled_priority_only_where_it_acts
  COMMAND sh -c "$<TARGET_FILE:kairos-agent> --id 1 --scenario ${SCN}/paper.yaml --settled-priority 3 2>&1; test $? -eq 2 && $<TARGET_FILE:kairos-plant> --scenario ${SCN}/paper.yaml --settled-priority 3 2>&1; test $? -eq 2 && $<TARGET_FILE:kairos-leader> --help | grep -q -- --settled-priority && echo all-refused-but-the-leader")
set_tests_properties(cli.settled_priority_only_where_it_acts PROPERTIES PASS_REGULAR_EXPRESSION "not expected: .*--settled-priority.*all-refused-but-the-leader")
# A Monte Carlo over fault seeds on two workers: the table and one directory per seed.
add_test(NAME cli.sim_montecarlo_over_seeds
  COMMAND sh -c "d=${CMAKE_CURRENT_BINARY_DIR}/runs/mc && rm -rf $d && $<TARGET_FILE:kairos-sim> --scenario ${SCN}/paper-baseline.yaml --set time.horizon=2 --set 'faults.events=[{kind: drop, topic: status, start: 0.01, duration: 2, probability: 0.3}]' --seeds 1-4 --jobs 2 --out $d -q && test $(ls -d $d/seed-*/summary.json | wc -l) -eq 4 && grep -q '| 1 | 4 | [0-4] | refused_samples |' $d/montecarlo.md")
set_tests_properties(cli.sim_montecarlo_over_seeds PROPERTIES TIMEOUT 120)
add_test(NAME cli.design_prints_the_allocation COMMAND kairos-design --scenario ${SCN}/paper.yaml)
set_tests_properties(cli.design_prints_the_allocation PROPERTIES PASS_REGULAR_EXPRESSION "T_W +[0-9.]+ s.*lambda_x required")
add_test(NAME cli.sim_help COMMAND kairos-sim --help)
set_tests_properties(cli.sim_help PROPERTIES PASS_REGULAR_EXPRESSION "--set")
set_tests_properties(cli.sim_baseline_sweep_meets_deadline cli.sim_writes_the_run_directory cli.sim_bad_override_is_a_clear_error
  cli.design_prints_the_allocation cli.sim_help PROPERTIES TIMEOUT 120)

# Distributed runs: real processes on this host over Fast DDS. Each script has
# a time limit, cleans up what it started by PID and fails on leftovers.
set(IT ${CMAKE_CURRENT_SOURCE_DIR}/integration)
set(IT_ARGS --bin ${CMAKE_BINARY_DIR}/bin --scenarios ${SCN} --work ${CMAKE_CURRENT_BINARY_DIR}/it)
find_program(PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
# The include rule of docs/architecture.md: no include points up a layer.
add_test(NAME lint.include_direction COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/tests/check_includes.py --root ${KAIROS_SOURCE_DIR})
# Size limits of docs/architecture.md: *_main.cpp <= 150 lines, functions <= 80 in agent/ plant/ leader/ attacker/ tools/.
add_test(NAME lint.sizes COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/tests/check_sizes.py --root ${KAIROS_SOURCE_DIR})
# The hostile-input corpus: every malformed scenario rejected with its own message, exit 1, no crash.
add_test(NAME cli.hostile_corpus
  COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/tests/hostile/run_corpus.py --bin ${CMAKE_BINARY_DIR}/bin
          --work ${CMAKE_CURRENT_BINARY_DIR}/hostile)

# One domain per test: when a run ends, the participants of another run on the
# same domain remove its participants, and Fast DDS 2.9 can then abort on an
# assertion in PDP::check_remote_participant_liveliness (a lease callback racing
# remove_remote_participant; docs/runtime.md). Seen once in CI with two scales
# sharing a domain.
# Scale 1 runs the paper's whole 60 s; the other scales its first 30 s, past
# T_p = 20 s (the literal law misses it at every scale, README.md, so the
# verdict is the same; what the shorter runs leave out is 30 s of equality).
set(domain 41)
foreach(scale 0.5 1 1.5 2 2.5)
  if(scale STREQUAL "1")
    set(horizon)
  else()
    set(horizon --horizon 30)
  endif()
  add_test(NAME it.lockstep_equals_sim.paper.s${scale}
    COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain ${domain} --scenario paper.yaml --scale ${scale} ${horizon})
  math(EXPR domain "${domain} + 1")
endforeach()
add_test(NAME it.lockstep_equals_sim.learned
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 22 --scenario paper-learned.yaml --scale 0.5)
add_test(NAME it.lockstep_equals_sim.planned
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 30 --scenario paper-learned.yaml --scale 2.5 --planned 4)
add_test(NAME it.lockstep_equals_sim.baseline
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 12 --scenario paper-baseline.yaml)
add_test(NAME it.lockstep_equals_sim.baseline_udp
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 46 --scenario paper-baseline.yaml --transport udp)
# Over a namespace's loopback that drops 1 % of the UDP datagrams (DDS-level
# loss, which the bus fault model does not make): still equal, value for value.
add_test(NAME it.lockstep_equals_sim.lossy_udp
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 47 --scenario paper-baseline.yaml --transport udp
          --drop 0.01 --horizon 8)
add_test(NAME it.lockstep_equals_sim.directed_ring5
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 13 --scenario directed-ring5.yaml)
# 20 s of the paper's 60 (up to T_p = 20 s): a secure lockstep run is 0.4x as fast
# (docs/security.md). The literal law never enters (README.md), so the verdict,
# a miss, is that of the whole run; what is left out is 40 s of equality on a secure bus.
add_test(NAME it.lockstep_equals_sim.paper_secure
  COMMAND ${PYTHON3} ${IT}/test_lockstep_equals_sim.py ${IT_ARGS} --domain 27 --scenario paper.yaml --secure --horizon 20)
add_test(NAME it.security COMMAND ${PYTHON3} ${IT}/test_security.py ${IT_ARGS} --domain 26)
add_test(NAME it.discovery_graph.paper
  COMMAND ${PYTHON3} ${IT}/test_discovery_graph.py ${IT_ARGS} --domain 14 --scenario paper-baseline.yaml)
add_test(NAME it.discovery_graph.directed_ring5
  COMMAND ${PYTHON3} ${IT}/test_discovery_graph.py ${IT_ARGS} --domain 15 --scenario directed-ring5.yaml)
add_test(NAME it.process_faults COMMAND ${PYTHON3} ${IT}/test_process_faults.py ${IT_ARGS} --domain 16)
add_test(NAME it.concurrent_runs COMMAND ${PYTHON3} ${IT}/test_concurrent_runs.py ${IT_ARGS} --domain 17)
add_test(NAME it.echo COMMAND ${PYTHON3} ${IT}/test_echo.py ${IT_ARGS} --domain 18)
add_test(NAME it.lost_sample_recovery COMMAND ${PYTHON3} ${IT}/test_lost_sample_recovery.py ${IT_ARGS} --domain 20)
add_test(NAME it.unacknowledged_teardown COMMAND ${PYTHON3} ${IT}/test_unacknowledged_teardown.py ${IT_ARGS} --domain 48)
# A stalled secure startup: an agent renews its participant (one attempt, no launcher).
add_test(NAME it.participant_renewal COMMAND ${PYTHON3} ${IT}/test_participant_renewal.py ${IT_ARGS} --domain 33)
# 30 s of the paper's 60: past the deadline (T_p = 20 s), and it runs serially (CI time).
add_test(NAME it.realtime_100hz COMMAND ${PYTHON3} ${IT}/test_realtime.py ${IT_ARGS} --domain 19 --horizon 30)
# In real time the leader publishes a period ahead: each x0 once, kairos-sim's value, written before its step's tick.
add_test(NAME it.realtime_leader_ahead COMMAND ${PYTHON3} ${IT}/test_realtime_leader.py ${IT_ARGS} --domain 59)
# Its checks are of real-time timing (x0 a period ahead, held at its step): alone, as the other real-time tests.
set_tests_properties(it.realtime_leader_ahead PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE LABELS integration)
# A late agent in real time (every command 15 ms after its state, at 100 Hz): used, and timed.
add_test(NAME it.late_commands COMMAND ${PYTHON3} ${IT}/test_late_commands.py ${IT_ARGS} --domain 58)
set_tests_properties(it.late_commands PROPERTIES TIMEOUT 120 LABELS integration)
add_test(NAME it.faults COMMAND ${PYTHON3} ${IT}/test_faults.py ${IT_ARGS} --domain 23)
# Real time beside a CPU hog (stress-ng --cpu 2), kill -9 of an agent, SCHED_FIFO: the guarantee holds.
add_test(NAME it.realtime_under_load
  COMMAND ${PYTHON3} ${IT}/test_realtime_load.py ${IT_ARGS} --domain 29 --priority 50 --hogs 2 --horizon 15)
# --realtime-priority auto (the default): SCHED_FIFO 50 in real time as root, normal scheduling with a warning unprivileged.
add_test(NAME it.realtime_priority_auto COMMAND ${PYTHON3} ${IT}/test_realtime_priority_auto.py ${IT_ARGS} --domain 57)
set_tests_properties(it.realtime_priority_auto PROPERTIES TIMEOUT 200 RUN_SERIAL TRUE LABELS integration)
add_test(NAME it.crash_realtime COMMAND ${PYTHON3} ${IT}/test_crash_realtime.py ${IT_ARGS} --domain 24)
# Namespace mode needs root (CI runs as root): namespaces, a bridge, UDP across them.
add_test(NAME it.netns COMMAND ${PYTHON3} ${IT}/test_netns.py ${IT_ARGS} --domain 25)
# The kernel's one neighbour table for all namespaces: the launcher raises a limit too small for the run.
add_test(NAME it.netns_neighbours COMMAND ${PYTHON3} ${IT}/test_netns_neighbours.py ${IT_ARGS} --domain 31)
set_tests_properties(it.netns_neighbours PROPERTIES TIMEOUT 300 LABELS integration)
add_test(NAME cli.emit_deployments COMMAND ${PYTHON3} ${IT}/test_emit.py ${IT_ARGS})
# A profiles file written late (a ConfigMap mounted by podman kube play) still loads.
add_test(NAME cli.late_profiles COMMAND ${PYTHON3} ${IT}/test_late_profiles.py ${IT_ARGS} --domain 34)
set_tests_properties(cli.late_profiles PROPERTIES TIMEOUT 120)
# A run's process leaves without a participant dispose (the Fast DDS 2.9 PDP assertion, docs/runtime.md).
add_test(NAME it.quiet_leave COMMAND ${PYTHON3} ${IT}/test_quiet_leave.py ${IT_ARGS} --domain 32)
set_tests_properties(it.quiet_leave PROPERTIES TIMEOUT 120 LABELS integration)
# kairos-record / kairos-echo --from / kairos-replay on a lockstep run.
add_test(NAME it.record COMMAND ${PYTHON3} ${IT}/test_record.py ${IT_ARGS} --domain 56)
set_tests_properties(it.record PROPERTIES TIMEOUT 300 LABELS integration)
# A leader restarted while a pinned agent is down joins the run (kairos-leader --joining) instead of waiting for it.
add_test(NAME it.leader_rejoins_while_agent_down COMMAND ${PYTHON3} ${IT}/test_leader_rejoin.py ${IT_ARGS} --domain 69)
set_tests_properties(it.leader_rejoins_while_agent_down PROPERTIES TIMEOUT 200 LABELS integration)
# A gated recorder that dies at start-up fails the run at once, naming it; one that dies mid-run does not.
add_test(NAME it.record_dies_at_startup COMMAND ${PYTHON3} ${IT}/test_record_startup.py ${IT_ARGS} --domain 66)
set_tests_properties(it.record_dies_at_startup PROPERTIES TIMEOUT 300 LABELS integration)
# deploy/containers.py's counted startup retry, with a stand-in for the deployment (no podman needed).
add_test(NAME cli.containers_startup_retry COMMAND ${PYTHON3} ${IT}/test_containers_retry.py)
set_tests_properties(cli.containers_startup_retry PROPERTIES TIMEOUT 60)
# Containers with podman: compose (multicast, server, secure) and kube play equal kairos-sim, a crashed agent
# container resumes; the fast image from this build's binaries (deploy/containers.sh). Needs root.
add_test(NAME it.containers COMMAND ${PYTHON3} ${IT}/test_containers.py ${IT_ARGS})
# COST: started first, so that its ~2 min do not trail the suite.
set_tests_properties(it.containers PROPERTIES TIMEOUT 1500 COST 10000 LABELS integration)
# They change or fill that table: never at the same time.
set_tests_properties(it.netns it.netns_neighbours it.containers PROPERTIES RESOURCE_LOCK kernel_neighbour_table)
# A foreign DDS peer (Cyclone DDS) as the run's leader and recorder; skipped where Cyclone is absent.
add_subdirectory(interop)
if(TARGET kairos-cyclone-peer)
  add_test(NAME it.interop COMMAND ${PYTHON3} ${IT}/test_interop.py ${IT_ARGS} --domain 50)
  set_tests_properties(it.interop PROPERTIES TIMEOUT 300 LABELS integration)
endif()
set_tests_properties(
  it.lockstep_equals_sim.paper.s0.5 it.lockstep_equals_sim.paper.s1 it.lockstep_equals_sim.paper.s1.5
  it.lockstep_equals_sim.paper.s2 it.lockstep_equals_sim.paper.s2.5 it.lockstep_equals_sim.baseline it.lockstep_equals_sim.learned it.lockstep_equals_sim.planned
  it.lockstep_equals_sim.baseline_udp it.lockstep_equals_sim.lossy_udp it.lockstep_equals_sim.directed_ring5 it.lockstep_equals_sim.paper_secure it.security
  it.discovery_graph.paper
  it.discovery_graph.directed_ring5 it.process_faults it.concurrent_runs it.echo it.lost_sample_recovery it.unacknowledged_teardown it.participant_renewal it.faults it.netns
  PROPERTIES TIMEOUT 300 LABELS integration)
# Timing-sensitive: alone on the machine.
set_tests_properties(it.realtime_100hz it.crash_realtime it.realtime_under_load PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS integration)

# The benchmark suite, briefly: checks that it runs end to end; asserts no
# speed, so it shares the machine with the other tests (its figures from CI
# mean nothing; bench/run.py without --quick, alone, measures).
if(KAIROS_BUILD_BENCH)
  add_test(NAME bench.quick
    COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/bench/run.py --bin ${CMAKE_BINARY_DIR}/bin
            --out ${CMAKE_CURRENT_BINARY_DIR}/bench-quick --quick --domain 21)
  set_tests_properties(bench.quick PROPERTIES TIMEOUT 300 LABELS bench)
  # kairos-floor's two-hop protocol runs to its end (an agent that dropped a
  # neighbour's early cmd(k-1) deadlocked it at step 2) beside the three-hop one.
  add_test(NAME bench.hop_floor_quick
    COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/bench/hop_floor.py --bin ${CMAKE_BINARY_DIR}/bin
            --out ${CMAKE_CURRENT_BINARY_DIR}/hop-floor-quick --rounds 1 --cases paper,ring5 --transports default
            --steps 200 --domain 64)
  set_tests_properties(bench.hop_floor_quick PROPERTIES TIMEOUT 120 LABELS bench)
  # kairos-floor's processes and Kairos's run together (same topics, types and
  # stamps), so bench/mixed_floor.py can tell which side costs the gap.
  add_test(NAME bench.mixed_floor_quick
    COMMAND ${PYTHON3} ${KAIROS_SOURCE_DIR}/bench/mixed_floor.py --bin ${CMAKE_BINARY_DIR}/bin
            --out ${CMAKE_CURRENT_BINARY_DIR}/mixed-floor-quick --rounds 1 --case paper --mixes FFF,KKK,FFK,KFF
            --transport default --steps 200 --domain 65)
  set_tests_properties(bench.mixed_floor_quick PROPERTIES TIMEOUT 180 LABELS bench)
endif()
