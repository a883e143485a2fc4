# .gitlab-ci.yml
physics-regression:
  image: rust:latest
  variables:
    GIT_SUBMODULE_STRATEGY: recursive   # dronesim in vendor/dronesim
    CARGO_HOME: $CI_PROJECT_DIR/.cargo
  cache:
    key:
      files:
        - vendor/dronesim/Cargo.lock
    paths:
      - .cargo/bin/
      - .cargo/registry/
      - vendor/dronesim/target/
  script:
    - cargo install --locked --path vendor/dronesim
    - .cargo/bin/dronesim golden check worlds/ --dir golden/ --junit junit.xml
  artifacts:
    when: always
    reports:
      junit: junit.xml
