# The suite of the README's CI recipe test (tests/client/ci_recipe_test.sh): the recipe with
# bench/paper.yaml, shortened to seconds of CI.
name: ci-recipe
cases:
  - name: arm3
    preset: paper-arm3
    controllers: [proposed, song_huang]
    scenario: {options: {duration: 2}}
    set: [controller.proposed.k=100]
    expect:
      - "*.diverged == 0"
