"""Recording to MCAP and reading it back: the recorder, the message schemas and their CDR
encoding, recovery of a recording cut short, replay, and the report's reader of runs.
"""
