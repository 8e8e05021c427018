"""Batch sorties flown end to end on the stand-in (run), locally or on a Dask cluster."""
