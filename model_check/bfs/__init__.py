"""The Python engine: breadth-first exploration of the model's own state graph.

``explore`` walks the graph and ``storage`` holds its states compactly; ``check`` judges
every property in one exploration (safety as states are expanded, liveness as lassos found by
``liveness`` afterwards) and is wrapped as :class:`~model_check.bfs.check.PythonEngine`, the
reference implementation of ``model_check.engine.Engine``.
"""
