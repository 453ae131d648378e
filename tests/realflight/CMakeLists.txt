# Tests of the reality-gap statistics (scripts/realflight/reality_gap.py); the C++ tests of src/realflight
# are in the main test binary (tests/CMakeLists.txt).
uwbsim_python_test(realflight.py.reality_gap test_reality_gap 120)
uwbsim_python_test(realflight.py.link_blocking test_link_blocking 120)
