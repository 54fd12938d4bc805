"""``help-alliance experiment`` (issue 15 section 2; spec/experiment.md): randomised missions
(``missions``), each run under every condition and measured (``runs``, ``metrics``), the
statistics per condition and slice (``summary``, ``stats``) and the figures (``plots``)."""
