"""Reporting, apart from the science: the science modules return rows, results and metrics; these modules turn them
into words, tables and figures, and never compute a result.

    text            a claim's verdict, a number or "–", a Markdown table, a share of the room
    paper           the paper's numbers (docs/paper_reported.yaml) under our names
    reconstruction  Table II beside the paper (notebook 04) and the two studies' text (11, 12)
    planning        Fig. ex2_1 beside the paper (08), where planning matters (09), the ablations (10)
    figures         Figs. ex2_1, ex2_2, ex2_3 and the studies' figures
    summary         results/summary.md, results/headline.json, results/paper_comparison.md, the README block
"""
