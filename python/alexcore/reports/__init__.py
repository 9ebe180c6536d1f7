"""Reports: the figures and pages of every stage, drawn in one style (figures). records (record
figures, data/plots.toml), fit (a fit, the structure check, a designed card), diagnosis (the HTML
page), demo (the demo's report.md), reconstruction, turbulence (Dryden spectra), studies, video
(a tracked video)."""
