"""Fitting: parameters from records. estimation (output and filter error of state-space models,
Cramér–Rao bounds, docs/estimation.md), flight_fit (fits of the flying ALEX to records:
``alexcore fit``), structure_check (the model-structure check), design (experiment design:
``alexcore design``)."""
