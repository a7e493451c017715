"""The run-file format every run and measured test shares: the command channels and how they
become drive commands again (:mod:`.commands`), and a run's ``test.yaml`` and merged command log
(:mod:`.record`)."""
