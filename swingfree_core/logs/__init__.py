"""Logs: MCAP records, CDR decoding, reading flight logs and repairing truncated ones.

Independent of the other layers (it knows message layouts, not dynamics). The node imports
only :mod:`.cdr` and :mod:`.messages`, which need no MCAP library; :mod:`.reader` and
:mod:`.recover` bring in mcap, lz4 and zstd.
"""
