# Tests of the channel fit (scripts/channel/fit_channel.py, conf/channel/util.xml, docs/channel/).
# The refit takes about a minute on an idle machine (several under load).
uwbsim_python_test(channel.py.fit test_channel_fit 600)
# Issue 20: the committed leave-one-placement-out table, predict.py, the presets' refit (a few seconds).
uwbsim_python_test(channel.py.persistent test_persistent_fit 300)
