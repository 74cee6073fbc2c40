# Table of contents. Chapter N lives in notebooks/NN_topic.md (a MyST Markdown notebook).
format: jb-book
root: book/intro
parts:
  - caption: Foundations
    numbered: true
    chapters:
      - file: notebooks/01_task
      - file: notebooks/02_mdps
      - file: notebooks/03_model_free
  - caption: About this book
    chapters:
      - file: book/bibliography
