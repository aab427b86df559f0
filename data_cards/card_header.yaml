# Fixed part of the dataset card's YAML header. The exporter adds license, pretty_name, size_categories,
# configs and dataset_info from the project and the data; keys given here are kept as written.
language:
  - en
language_creators:
  - expert-generated
annotations_creators:
  - expert-generated
multilinguality:
  - monolingual
task_categories:
  - image-text-to-text
  - robotics
tags:
  - social-navigation
  - robot-navigation
  - vision-language
  - multi-action
  - ranking
  - human-annotated
