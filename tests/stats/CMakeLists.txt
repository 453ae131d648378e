# Tests of the statistics every results table uses (scripts/stats/).
uwbsim_python_test(stats.py.intervals test_intervals 300)
