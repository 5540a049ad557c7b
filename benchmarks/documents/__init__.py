"""The documents as measurements: every table, figure-bearing paragraph and plot of README.md and docs/*.md
is a generated block, rendered from named JSON files by a function of this package.

A block sits in its document between `<!-- KIND:NAME -->` and `<!-- /KIND:NAME -->` (KIND is `table`, `text`
or `figure`); `registry.BLOCKS` names, for each, its document, its JSON and the function that renders it.
`python -m benchmarks tables` rewrites every block from its JSON; `--check` changes nothing and fails
where a block differs (`command.main`).
"""
