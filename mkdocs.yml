# The documentation site: the project's guides in docs/ plus an API reference generated from
# the docstrings (docs/api.md, rendered by mkdocstrings). Build it with `make docs`.
site_name: startcurriculum
docs_dir: docs
# Plain .html files (results.md -> results.html), so that results.md and results/README.md do
# not both become results/index.html, and so that the built site reads from the disk.
use_directory_urls: false
strict: true

theme:
  name: mkdocs

nav:
  - Results: results.md
  - Results folder: results/README.md
  - Settings: settings.md
  - Methods: methods.md
  - Paper settings: paper-settings.md
  - Extending: extending.md
  - Run directory: run-directory.md
  - Reliability: reliability.md
  - Benchmarks: benchmarks.md
  - Curriculum benchmark: benchmark.md
  - Ray cluster: cluster.md
  - MuJoCo campaign: campaign.md
  - API reference: api.md

# The per-sweep tables under results/<sweep>/ are reached from the results pages' links, not
# from the nav.
not_in_nav: |
  /results/*/**

# results.md shows a figure from the repository's results/ folder (../results/...), outside
# docs/: the link is right on GitHub, where the guides are read, so a link to a file that is not
# among the docs is reported as info. Unresolved cross-references in the docstrings (autorefs)
# are still warnings, and `strict` makes them errors.
validation:
  links:
    not_found: info

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_signature: true
            show_signature_annotations: true
            separate_signature: true
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
