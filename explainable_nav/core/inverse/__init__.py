"""Inverse planning: the weights closest to the user's under which a chosen plan is optimal.

:mod:`.infer` is the entry point (:func:`~.infer.infer_weights`); :mod:`.cuts` solves its LPs by
constraint generation under ``total``; :mod:`.why` says, when no weights do it, which plan beats
the chosen one.
"""
