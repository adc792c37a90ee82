"""The instructors' side of labkit: hidden tests, the grader and the solved notebooks.

Nothing imports :mod:`autograder`: not :mod:`labkit` (what students get), not :mod:`solutions`.
It imports both. Its pieces:

- :mod:`autograder.notebook`: read a submission, find its exercise cells, run it top to bottom
  into a namespace (:func:`~autograder.notebook.run_notebook`);
- :mod:`autograder.plugin`: the pytest plugin of the hidden tests (fixtures ``student`` and
  ``ref``, markers ``points`` and ``exercise``, the result collector);
- ``autograder/hidden/test_<notebook>.py``: the hidden tests, one file per notebook, loaded by
  path (never collected by the kit's own test run);
- :mod:`autograder.jail`: one separate, limited process per submission (bubblewrap when it
  works here, a documented fallback with a warning otherwise), killed from outside on timeout;
  a package of its parts, :mod:`autograder.jail.worker` the program that runs inside it;
- :mod:`autograder.cells`: one model of a notebook run (cell file names, namespace, cell
  errors) shared by the in-process runner and the jail's worker;
- :mod:`autograder.manifest`: what is public, read by the jail, the release and the
  Gradescope bundle;
- :mod:`autograder.boundary`: the only things that cross back: frames of JSON and raw array
  bytes with a fixed schema and size caps (``np.frombuffer`` from whitelisted dtypes: no pickle,
  no object arrays, base ndarrays);
- :mod:`autograder.grade`: :func:`~autograder.grade.grade_notebook` runs a submission in the
  jail, then its hidden tests on the trusted side (``student`` calls cross the boundary), and
  returns a :class:`~autograder.grade.GradeResult`; ``isolation="inprocess"`` for trusted
  notebooks only;
- :mod:`autograder.batch`: a whole class: grades.csv, feedback, Gradescope results.json, a run
  summary, resumable;
- :mod:`autograder.cli`: ``labkit-grade NOTEBOOK [--json OUT]`` and
  ``labkit-grade SUBMISSIONS --out DIR [--jobs N]`` (also ``python -m autograder``);
- :mod:`autograder.solve`: ``python -m autograder.solve --out build/solved``, the solved
  notebooks, generated from the stubs and :mod:`solutions`.

The hidden tests never see the submission's objects: ``student.f(x)`` encodes ``x`` (a copy),
calls ``f`` in the jail and decodes the result, so they are written exactly as they were for
the in-process grader.
"""
