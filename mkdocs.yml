# strongarm's manual: `make docs` builds it into site/ with no network access
# (site/index.html opens from the disk). The home page is README.md; each command page
# shows the --help text of the installed code; the API reference comes from the numpydoc
# docstrings (mkdocstrings). Hooks: scripts/mkdocs_hooks.py.
site_name: strongarm
site_description: Smooth, certified joint trajectories that let a robot arm carry more than its rated payload
docs_dir: docs
site_dir: site
use_directory_urls: false  # plain .html files: the site opens from file:// offline
exclude_docs: |
  /api/
  /bench/
theme:
  name: readthedocs
  highlightjs: false  # it would load from a CDN; code is highlighted by Pygments instead
  navigation_depth: 3
extra_css:
  - css/pygments.css
  - css/extra.css
hooks:
  - scripts/mkdocs_hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - attr_list
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.superfences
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
            show_root_heading: false
            show_root_toc_entry: false
            members_order: alphabetical
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true
            heading_level: 2
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Concepts:
      - The method: concepts/method.md
      - Certification: concepts/certification.md
      - Scenes and clearance: concepts/scenes.md
      - Tool poses, lines, vias: concepts/poses.md
      - Reach and the level walk: concepts/reach.md
  - The spec file: spec.md
  - The result format: results.md
  - Commands:
      - Overview: commands/index.md
      - solve: commands/solve.md
      - payload: commands/payload.md
      - bangbang: commands/bangbang.md
      - compare: commands/compare.md
      - analysis: commands/analysis.md
      - batch: commands/batch.md
      - export: commands/export.md
      - track: commands/track.md
      - view: commands/view.md
      - report: commands/report.md
      - animate: commands/animate.md
  - From Python: python.md
  - The planning service: serve.md
  - API reference: api.md
  - Benchmarks:
      - Overview: benchmarks/index.md
      - Scenes and cluttered cells: benchmarks/clutter.md
      - The paper's tasks: benchmarks/paper.md
      - Solvers and speed: benchmarks/solvers.md
      - Per-start cost: benchmarks/per_start.md
      - Payloads: benchmarks/payload.md
      - Reach and the level walk: benchmarks/reach.md
      - Tool poses: benchmarks/poses.md
      - Requests: benchmarks/requests.md
      - The restructure: benchmarks/restructure.md
      - The minimum-effort bound: benchmarks/effort_bound.md
      - Cycle time on a real arm: benchmarks/cycle_time.md
  - Design and decisions: design.md
