# Table of contents of the coordlearn book (Jupyter Book 1, sphinx-external-toc format).
# Every chapter is a MyST Markdown notebook in book/ (file names without the .md suffix).
format: jb-book
root: book/01_introduction
chapters:
  - file: book/02_mdps
  - file: book/03_dec_mdps
  - file: book/04_independence
  - file: book/05_approaches
  - file: book/06_small_domains
  - file: book/07_large_domains
  - file: book/08_report
  - file: book/09_environments
  - file: book/10_robustness
  - file: book/11_future_work
  - file: book/notes
  - file: book/glossary
  - file: book/references
