# GitLab CI: build, test and replay the regression baselines on every merge
# request and push; the overnight job (ci/nightly.sh) on a pipeline schedule.
# Copy to .gitlab-ci.yml (docs/CI.md).
image: debian:12

variables:
  CCACHE_DIR: "$CI_PROJECT_DIR/.ccache"
  CCACHE_MAXSIZE: "500M"

cache:
  key: ccache-$CI_COMMIT_REF_SLUG
  fallback_keys:
    - ccache-$CI_DEFAULT_BRANCH
  paths:
    - .ccache

stages:
  - test
  - nightly

.setup: &setup
  - bash ci/install-deps.sh
  - cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache

build-and-test:
  stage: test
  rules:
    - if: $CI_PIPELINE_SOURCE == "schedule"
      when: never
    - when: on_success
  script:
    - *setup
    - cmake --build build --parallel 2
    - ctest --test-dir build --output-on-failure --parallel 2 --label-exclude slow --output-junit ctest-junit.xml
    - ./build/bin/safeprio regress assets/baselines/*.json --replay-only --junit build/regress-junit.xml
  artifacts:
    when: always
    reports:
      junit:
        - build/ctest-junit.xml
        - build/regress-junit.xml

nightly:
  stage: nightly
  timeout: 4h
  rules:
    - if: $CI_PIPELINE_SOURCE == "schedule"
  variables:
    BUILD_DIR: build
    NIGHTLY_OUT: runs/nightly
    THREADS: "2"
  script:
    - *setup
    - bash ci/nightly.sh
  artifacts:
    when: always
    expire_in: 30 days
    paths:
      - runs/nightly
    reports:
      junit:
        - runs/nightly/bench-junit.xml
        - runs/nightly/regress-junit.xml
