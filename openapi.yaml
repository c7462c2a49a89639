openapi: 3.0.3
info:
  title: rotorsweep
  version: 0.1.0
  description: |
    Bifurcation sweeps of a fractional-order-damped rub-impact Jeffcott rotor, as a service.

    A job is a spec (model, numerics, outputs, one or two sweep axes) expanded into indexed
    points; in-process and remote workers compute them; the API serves the results as pages of
    point objects, as CSV and JSON downloads, as a long CSV of every Poincare sample, and in
    completion order from a cursor (`results.bin`, what a live diagram fetches), and recomputes
    any point's trajectory or spectrum on demand.

    Conventions:

    - Every `/api/v1` call needs `Authorization: Bearer TOKEN` (a token from
      `rotorsweep user add` or `rotorsweep token create`); the dashboard's pages (`/`,
      `/jobs/{job}`, `/jobs/{job}/points/{index}`) and `/assets/{file}`, `/healthz`,
      `/metrics`, this reference (`/api/docs`) and this document (`/api/openapi.json`,
      `/api/openapi.yaml`) are public (they show no job's content, only pages, counts and
      the contract; the page's script calls the API with the token it holds).
    - Every operation carries `x-access`, the one statement of who may call it (the server
      reads it from this file): `public` (no token), `read` (any signed-in admin or member;
      with `serve --public-read` also a request without an `Authorization` header),
      `read-costly` (a read that computes: figures, trajectories, spectra, the analyses; any
      signed-in admin or member, never anonymous, even with `--public-read`), `member`
      (any signed-in admin or member, acting for themselves), `owner` (the job's owner or an
      admin), `admin`, `lease` (admin, member or worker tokens). A worker token (role
      `worker`) on any other route is a 403; a missing, wrong, revoked or expired token, or a
      disabled user's, is a 401 (also on a public-read server: a bad token never reads
      anonymously).
    - Each token has a request budget (`serve --rate-limit`), each user one over all of
      their tokens (`--user-rate-limit`), and under `--public-read` each client address one
      for its anonymous reads (`--anon-rate-limit`): past any, 429 `rate_limited` with
      `Retry-After`.
    - Every 4xx and 5xx answer has the body `{"error": {"code", "message", "field"}}`
      (`Error`); `field` names the part of the request at fault (`model.alpha`, `limit`) or is
      null. An invalid job spec is a 400 (not 422) with the spec's code: `invalid_json`
      (malformed JSON, wrong type, unknown field, missing sweep), `out_of_range`,
      `too_many_points`, `unknown_preset`.
    - A job id or point index that is not the decimal form of an existing one is a 404 whatever
      its form (`abc`, `017`, `-1`), never a 400.
    - Every user may read every job; changing one (pause, resume, cancel, retry, delete) is for
      its owner or an admin (403 otherwise); a change the job's state does not allow is a 409.
    - Floats round-trip bitwise: they are written in their shortest exact form.
    - Every answer (API, pages, assets, errors) carries `Content-Security-Policy:
      default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:;
      connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self';
      frame-ancestors 'none'`, `Referrer-Policy: no-referrer`, `X-Content-Type-Options:
      nosniff` and `X-Frame-Options: DENY`.
servers:
  - url: http://127.0.0.1:8080
security:
  - bearerAuth: []

paths:
  /:
    get:
      operationId: dashboard
      summary: The dashboard page (HTML); `/#token=TOKEN` signs the browser in
      description: |
        A sign-in link carries the token in the fragment (`/#token=TOKEN`), which the browser
        sends neither to the server nor in any `Referer`; the page stores it in localStorage,
        removes it from the address bar at once, and asks before it replaces a signed-in user.
      security: []
      parameters:
        - name: token
          in: query
          required: false
          deprecated: true
          description: |
            The old form of a sign-in link: the page signs in with it as with `#token=` (and
            removes it from the address), but it travels to the server in the request line.
            The server ignores it and never echoes it.
          schema:
            type: string
      x-access: public
      responses:
        '200':
          $ref: '#/components/responses/DashboardPage'
        '304':
          description: The client's copy (If-None-Match) is current.

  /jobs/{job}:
    get:
      operationId: dashboardJob
      summary: The dashboard's job page (the same HTML as `/`; its script draws the job)
      x-access: public
      security: []
      parameters:
        - name: job
          in: path
          required: true
          description: |
            A job id. The page is served for any value (its script shows the API's 404), so
            the parameter is not `{id}`, whose routes answer 404 for an unknown job.
          schema:
            type: string
      responses:
        '200':
          $ref: '#/components/responses/DashboardPage'
        '304':
          description: The client's copy (If-None-Match) is current.

  /jobs/{job}/points/{index}:
    get:
      operationId: dashboardPoint
      summary: The dashboard's point inspector (the same HTML as `/`)
      x-access: public
      security: []
      parameters:
        - name: job
          in: path
          required: true
          schema:
            type: string
        - name: index
          in: path
          required: true
          schema:
            type: string
      responses:
        '200':
          $ref: '#/components/responses/DashboardPage'
        '304':
          description: The client's copy (If-None-Match) is current.

  /assets/{file}:
    get:
      operationId: dashboardAsset
      summary: A file of the dashboard (ES module or style sheet), compiled into the binary
      description: |
        Served with `Cache-Control: no-cache` and a strong `ETag` of its bytes: a browser
        revalidates and gets a 304 until the server is upgraded.
      x-access: public
      security: []
      parameters:
        - name: file
          in: path
          required: true
          description: app.js, api.js, dom.js, list.js, job.js, diagram.js, map.js, analysis.js, inspector.js, plot.js, regimes.js, reference.js (the API reference page's), style.css.
          schema:
            type: string
            example: app.js
      responses:
        '200':
          description: The file.
          headers:
            ETag:
              schema:
                type: string
          content:
            text/javascript:
              schema:
                type: string
            text/css:
              schema:
                type: string
        '304':
          description: The client's copy (If-None-Match) is current.
        '404':
          $ref: '#/components/responses/NotFound'

  /healthz:
    get:
      operationId: healthz
      x-access: public
      summary: Liveness (no token)
      security: []
      responses:
        '200':
          description: The server is up.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [status]
                properties:
                  status:
                    type: string
                    enum: [ok]

  /metrics:
    get:
      operationId: metrics
      x-access: public
      summary: Prometheus metrics (no token)
      description: |
        Text format 0.0.4. Gauges from the database: `rotorsweep_queue_depth`,
        `rotorsweep_points_running`, `rotorsweep_points_done`, `rotorsweep_points_failed`;
        counters of this server's in-process workers: `rotorsweep_workers`,
        `rotorsweep_point_compute_seconds_total`, `rotorsweep_point_compute_count`,
        `rotorsweep_batches_total`; spot checks of remote results since start
        (`serve --verify-fraction`): `rotorsweep_verification_checks_total` (results
        recomputed and compared), `rotorsweep_verification_failures_total` (mismatches, each
        of which disabled its token).
      security: []
      responses:
        '200':
          description: The metrics.
          content:
            text/plain:
              schema:
                type: string
        '500':
          $ref: '#/components/responses/InternalError'

  /api/docs:
    get:
      operationId: apiReference
      summary: This reference as a page (HTML), rendered from openapi.json by the server's own script
      description: |
        Every operation of this document with its method, path, access class, parameters,
        request and response schemas and error codes, drawn in the browser from
        `/api/openapi.json` (assets `reference.js` and `style.css`; nothing is fetched from
        outside, so it works offline). `Cache-Control: no-cache` with an `ETag`.
      x-access: public
      security: []
      responses:
        '200':
          description: The page.
          headers:
            ETag:
              schema:
                type: string
          content:
            text/html:
              schema:
                type: string
        '304':
          description: The client's copy (If-None-Match) is current.

  /api/openapi.json:
    get:
      operationId: openapiJson
      summary: This document as JSON (no token)
      description: |
        openapi.yaml as the server embeds it (the same file it reads every route's `x-access`
        from), converted to JSON once: equal, value for value, to the YAML parsed. Response
        codes are object keys, so they are strings here as in any JSON OpenAPI document.
      x-access: public
      security: []
      responses:
        '200':
          description: The OpenAPI document.
          headers:
            ETag:
              schema:
                type: string
          content:
            application/json:
              schema:
                type: object
                required: [openapi, info, paths]
                properties:
                  openapi:
                    type: string
                  info:
                    type: object
                  paths:
                    type: object
        '304':
          description: The client's copy (If-None-Match) is current.
        '500':
          $ref: '#/components/responses/InternalError'

  /api/openapi.yaml:
    get:
      operationId: openapiYaml
      summary: This document as written (YAML, no token)
      x-access: public
      security: []
      responses:
        '200':
          description: openapi.yaml, byte for byte.
          headers:
            ETag:
              schema:
                type: string
          content:
            application/yaml:
              schema:
                description: The document (a YAML mapping, the same one as openapi.json).
                type: object
                required: [openapi, info, paths]
        '304':
          description: The client's copy (If-None-Match) is current.

  /api/v1/me:
    get:
      operationId: me
      summary: The caller (the token's user), so that a client can show only what it may do
      x-access: member
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The caller.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Me'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs:
    post:
      operationId: createJob
      x-access: member
      summary: Submit a job spec; every point is queued
      description: |
        The spec is checked against its ranges and against the server's limits, computed by the
        cost model of every stage of a point before anything runs (`rotorsweep serve
        --max-*` flags; defaults): at most 1,000,000 points a job (`too_many_points`); at most
        100,000,000 RK4 steps a point, (discard + keep) * steps_per_period (field `numerics`);
        at most 64 MiB allocated by a point (the GL operator's history and weights, both
        trajectories with the Lyapunov exponent; field `numerics.memory`, or `numerics.order`);
        at most 1 MiB of stored result a point, 32 bytes a kept period (field `numerics.keep`),
        and 16 GiB a job; at most 1e11 units of work a point (about one flop each: the
        integration, the Lyapunov pass and the classification; field `outputs.lyapunov` when the
        point fits without it, `numerics.memory` for GL, else `numerics`). Each is a 400
        `out_of_range` whose message names the limit. A GL `memory` longer than the run costs
        what the run holds (it is full memory). Bodies are parsed straight into the typed spec;
        concurrent large bodies wait for a share of a 64 MiB budget.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/JobSpec'
      responses:
        '201':
          description: The job, state `queued`.
          headers:
            Location:
              description: The job's URL.
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
          links:
            GetJob:
              operationId: getJob
              parameters:
                id: '$response.body#/id'
            ListPoints:
              operationId: listPoints
              parameters:
                id: '$response.body#/id'
            PauseJob:
              operationId: pauseJob
              parameters:
                id: '$response.body#/id'
            ResumeJob:
              operationId: resumeJob
              parameters:
                id: '$response.body#/id'
            CancelJob:
              operationId: cancelJob
              parameters:
                id: '$response.body#/id'
            RetryJob:
              operationId: retryJob
              parameters:
                id: '$response.body#/id'
            GetTrajectory:
              operationId: getTrajectory
              parameters:
                id: '$response.body#/id'
                index: 0
            GetSpectrum:
              operationId: getSpectrum
              parameters:
                id: '$response.body#/id'
                index: 0
            ExportPointsCsv:
              operationId: exportPointsCsv
              parameters:
                id: '$response.body#/id'
            DeleteJob:
              operationId: deleteJob
              parameters:
                id: '$response.body#/id'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
    get:
      operationId: listJobs
      x-access: read
      summary: The jobs, newest first
      parameters:
        - name: state
          in: query
          required: false
          schema:
            $ref: '#/components/schemas/JobState'
        - name: owner
          in: query
          required: false
          description: Only the jobs of this user name.
          schema:
            type: string
        - name: spec
          in: query
          required: false
          description: |
            Also each job's `spec` (and a refine job's `refinement`), as `GET /jobs/{id}` gives
            them; then a page holds at most 20 jobs whatever `limit` asks (`next_offset` pages
            on), since a stored spec may be up to a body's 1 MiB. Without it (the default) a listing's size follows the number of jobs,
            not their specs.
          schema:
            type: boolean
            default: false
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/Offset'
      responses:
        '200':
          description: A page of jobs.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getJob
      x-access: read
      summary: One job with its progress and spec
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
    delete:
      operationId: deleteJob
      x-access: owner
      summary: Delete a job and its points (owner or admin)
      description: |
        From the 204 on, the job answers 404 everywhere, its leases stop holding (their reports
        store nothing) and it no longer counts against its owner's quota. Its stored points and
        records are removed afterwards, a slice at a time between the server's other writes, so
        that deleting a large job never holds up anyone's reports; a restart takes up a deletion
        cut short. Cached copies of its results in other jobs stay.
      responses:
        '204':
          description: Deleted.
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/pause:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      operationId: pauseJob
      x-access: owner
      summary: queued or running -> paused (owner or admin); no new leases
      responses:
        '200':
          $ref: '#/components/responses/JobChanged'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/resume:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      operationId: resumeJob
      x-access: owner
      summary: paused -> queued or running (owner or admin)
      responses:
        '200':
          $ref: '#/components/responses/JobChanged'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      operationId: cancelJob
      x-access: owner
      summary: queued, running or paused -> cancelled (owner or admin); queued points never run
      responses:
        '200':
          $ref: '#/components/responses/JobChanged'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/retry:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      operationId: retryJob
      x-access: owner
      summary: Re-queue the failed points (owner or admin); 409 if none failed
      responses:
        '200':
          $ref: '#/components/responses/JobChanged'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: listPoints
      x-access: read
      summary: The finished points (ok, diverged or failed) with index >= offset, in index order
      description: |
        `next_offset` is the offset to ask for next, or null when no finished point lies
        beyond this page. Points still queued or running are not in the pages; they appear once
        they finish.
      parameters:
        - name: offset
          in: query
          required: false
          description: The smallest point index to return.
          schema:
            type: integer
            minimum: 0
            maximum: 9223372036854775807
            default: 0
        - $ref: '#/components/parameters/Limit'
      responses:
        '200':
          description: A page of points.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PointPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points.csv:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: exportPointsCsv
      x-access: read
      summary: Every finished point as one CSV row, in index order, streamed
      description: |
        A header line, then one line per finished point. Streamed from the database page by
        page, so the server's memory does not grow with the job. Floats are written in their
        shortest round-trip form.
      responses:
        '200':
          description: The table.
          headers:
            Content-Disposition:
              schema:
                type: string
          content:
            text/csv:
              schema:
                type: string
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points.json:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: exportPointsJson
      summary: Every finished point as a point object, in index order, streamed
      description: |
        `{"points": [point, ...]}`, the form `rotorsweep sweep --out x.json` writes. Streamed
        from the database page by page (flat server memory); floats in their shortest
        round-trip form, so parsing with a correct parser gives the stored numbers bitwise.
      x-access: read
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The points.
          headers:
            Content-Disposition:
              schema:
                type: string
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [points]
                properties:
                  points:
                    type: array
                    items:
                      $ref: '#/components/schemas/Point'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/samples.csv:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: exportSamplesCsv
      summary: The long ("tidy") table, one row per Poincare sample, in index order, streamed
      description: |
        Header `index,s,alpha,beta,zeta,f,regime,sample,x,xdot,y,ydot`, then one line per
        Poincare sample of every finished point (`sample` counts the kept periods from 0; a
        diverged point has the rows recorded before it diverged; a failed point has none).
        The layout pandas or R want for plotting a diagram:
        `pd.read_csv(url).plot.scatter("s", "x")`. Streamed with flat server memory; floats in
        their shortest round-trip form.
      x-access: read
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The table.
          headers:
            Content-Disposition:
              schema:
                type: string
          content:
            text/csv:
              schema:
                type: string
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points.parquet:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: exportPointsParquet
      x-access: read
      summary: Every finished point as one row of a Parquet file, in index order, streamed
      description: |
        The table of points.csv with proper types (docs/export.md): `index` INT64, `status`
        string, `s, alpha, beta, zeta, f` DOUBLE, `regime` string, `period` INT32, `lle, max_r,
        rub_fraction` DOUBLE (each null where the point object has null), `x, y` lists of
        DOUBLE (a failed point's are empty), `branch` string (a continuation job), `sample`
        INT64 (a basin job), `computed_by_worker, computed_by_user` string. Every float is
        the point object's value bit for bit. The key/value metadata holds `rotorsweep.table`,
        `rotorsweep.job`, `rotorsweep.spec` and `rotorsweep.spec_sha256`. Streamed one row
        group at a time (flat server memory); the footer comes last, so a body cut short by
        an error is not a readable file. `pd.read_parquet(url)` or `pl.read_parquet(url)`.
      responses:
        '200':
          description: The table.
          headers:
            Content-Disposition:
              schema:
                type: string
          content:
            application/vnd.apache.parquet:
              schema:
                type: string
                format: binary
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/samples.parquet:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: exportSamplesParquet
      x-access: read
      summary: The long ("tidy") table of samples.csv as a Parquet file, in index order, streamed
      description: |
        One row per Poincare sample of every finished point, the columns of samples.csv with
        proper types: `index` INT64, `s, alpha, beta, zeta, f` DOUBLE, `regime` string,
        `sample` INT32 (the kept period, from 0), `x, xdot, y, ydot` DOUBLE; no nulls (a failed
        point has no row). Floats bit for bit as in the point objects; metadata and streaming
        as points.parquet.
      responses:
        '200':
          description: The table.
          headers:
            Content-Disposition:
              schema:
                type: string
          content:
            application/vnd.apache.parquet:
              schema:
                type: string
                format: binary
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/results.bin:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: resultsSince
      summary: Results in completion order after a cursor, compact binary (for live diagrams)
      description: |
        Every point gets a completion number (1, 2, ... within its job) when its result is
        stored; the job object's `result_seq` is the latest. This answers the results with a
        number above `after`, in that order, at most `limit`, so that a client drawing a job
        while it runs fetches only what is new: ask with `after=0`, then with the `cursor` of
        each answer. Failed points have no result and are not listed (see `/points`).

        Little-endian layout: a 24-byte header (`"RSR1"`; u32 n; u32 more (1: ask again);
        u32 axes; f64 cursor), then n records: u32 index, u32 rows m, u8 status (0 ok,
        1 diverged), u8 regime (0 periodic, 1 quasi-periodic, 2 chaotic, 3 diverged),
        u16 period, f32 LLE (NaN if not computed), f64 first axis value, f64 second axis value
        (NaN for one axis), f32 max R, u32 diverged period (0: none), then m f32 Poincare X and
        m f32 Poincare Y (rounded to single precision; the exact values are in the point
        objects). Every record is a multiple of 4 bytes long. In numpy:
        `np.frombuffer(body, "<f4", m, offset + 40)`.

        `samples=2` is the drawing form the dashboard asks for: the magic is `"RSR2"`, the
        heads are the same, and a record with m > 0 has after its head f32 X low, f32 X step,
        f32 Y low, f32 Y step, then m u16 X codes and m u16 Y codes (a sample is low + code x
        step; code 65535: not a finite number; a record is 56 + 4m bytes, 40 when m = 0). The
        codes span each point's own range in 65,534 steps, so a sample is within half a step
        of its value (plus f32 rounding); a periodic orbit's equal codes compress well.

        Sent gzip-encoded to a client that accepts it (`Accept-Encoding: gzip`; so are the
        other downloads), with a weak `ETag` made of the job, the query and the job's result
        state (its latest completion number, done count and last change), and
        `Cache-Control: private, no-cache`: asked again with `If-None-Match` holding that
        tag, the answer is a body-less 304 until a result arrives or is withdrawn (a reload
        of a finished job costs no transfer of its results, and the server reads none).
      x-access: read
      parameters:
        - name: If-None-Match
          in: header
          required: false
          description: An ETag of an earlier answer (or a list of them, or `*`).
          schema:
            type: string
        - name: after
          in: query
          required: false
          description: Completion number to start after (0, the default, is the beginning).
          schema:
            type: integer
            minimum: 0
            maximum: 9007199254740992
        - name: limit
          in: query
          required: false
          description: At most this many points (default 2000).
          schema:
            type: integer
            minimum: 1
            maximum: 20000
        - name: samples
          in: query
          required: false
          description: 0 to leave the samples out (m = 0; for regime and LLE maps), 1 (default) to send them as f32, 2 as 16-bit codes for drawing ("RSR2").
          schema:
            type: integer
            minimum: 0
            maximum: 2
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '304':
          description: The client's copy (If-None-Match) is current.
          headers:
            ETag:
              schema:
                type: string
        '200':
          description: The page.
          headers:
            ETag:
              description: 'A weak tag of this answer: `W/"r{id}-{after}-{limit}-{samples}-{cursor}-{n}-{more}"`.'
              schema:
                type: string
          content:
            application/octet-stream:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points/{index}:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/PointIndex'
    get:
      operationId: getPoint
      x-access: read
      summary: One finished point (404 until it has finished)
      responses:
        '200':
          description: The point object.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Point'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/jobs/{id}/points/{index}/trajectory:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/PointIndex'
    get:
      operationId: getTrajectory
      x-access: read-costly
      summary: The point's phase trajectory over the kept window, recomputed
      description: |
        (T, X, X', Y, Y') at every `stride`-th step of the kept window (of the steps reached, if
        the point diverged). Any point of the job can be asked for, finished or not, except a
        point of a continuation chain whose predecessor has not finished (409
        `predecessor_pending`): such a point is recomputed from its predecessor's stored end
        state (from its initial conditions when it is the first of its chain or its predecessor
        diverged or failed), so that the rows at the period starts are its Poincare set. Checked
        against the cost model before it runs: 400 `out_of_range` with field `stride` when the
        answer would hold more than 200,000 rows (`--max-trajectory-rows`) or allocate more than
        128 MiB (`--max-detail-bytes`), and 400 `too_expensive` with field `numerics` when the
        point costs more than 1e10 units of work to recompute (`--max-detail-work`). A client
        that disconnects leaves the computation to finish within that bound, holding its
        concurrency permit until it ends.
      parameters:
        - $ref: '#/components/parameters/Stride'
      responses:
        '200':
          description: The trajectory.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Trajectory'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '409':
          $ref: '#/components/responses/PredecessorPending'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/points/{index}/spectrum:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/PointIndex'
    get:
      operationId: getSpectrum
      x-access: read-costly
      summary: The power spectrum of X(T) over the kept window, recomputed
      description: |
        Frequencies in multiples of the rotation frequency, power normalised to a largest bin
        of 1, the peaks strongest first. `stride` must divide the job's steps_per_period (400
        with field `stride` otherwise). Checked against the cost model before it runs: 400
        `out_of_range` with field `stride` when its rows and FFT would allocate more than
        128 MiB (`--max-detail-bytes`; a larger stride samples less), 400 `too_expensive` with
        field `numerics` when the point costs more than 1e10 units of work to recompute.
      parameters:
        - name: max_order
          in: query
          required: false
          description: The highest frequency, in multiples of the rotation frequency.
          schema:
            type: number
            minimum: 0
            exclusiveMinimum: true
            maximum: 1000
            default: 3
        - $ref: '#/components/parameters/Stride'
      responses:
        '200':
          description: The spectrum.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Spectrum'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '409':
          $ref: '#/components/responses/PredecessorPending'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/diagram.png:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getDiagramPng
      x-access: read-costly
      summary: The job's bifurcation diagram (one axis) or regime map (two axes), as PNG
      description: |
        One axis: the X and Y Poincare samples of every finished point against the swept
        parameter (`var` picks the panels), coloured by regime with a legend, a continuation
        "both" job's by branch as the dashboard draws it (up blue, dots left; down orange, dots
        right), or black as the paper prints (`color`); diverged points are crosses along the bottom of the first panel.
        Two axes: one cell per finished point coloured by regime, first axis along x, and beside
        it the heat map of the largest Lyapunov exponent when the job computed it (`var` and
        `color` do not apply). Axes are labelled in the paper's symbols (s, α, β, ζ, f; X, Y).
        A running job is drawn as it stands. The points are read from the database page by page,
        so that the server's memory does not grow with the job. 400 names the parameter at fault
        (`width`, `height` outside 200..=4096, `var`, `color`); 409 when the job has no finished
        point yet.
      parameters:
        - $ref: '#/components/parameters/Width'
        - $ref: '#/components/parameters/Height'
        - name: var
          in: query
          required: false
          description: The Poincare coordinate(s) of a one-axis diagram, X above Y for both.
          schema:
            type: string
            enum: [x, y, both]
            default: both
        - name: color
          in: query
          required: false
          description: Colour samples by regime (with a legend), by branch (a continuation both job's up and down branches in the page's two colours, its default; any other job is drawn by regime), or black.
          schema:
            type: string
            enum: [regime, branch, black]
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The figure.
          content:
            image/png:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/NotReady'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/diagram.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getDiagramSvg
      x-access: read-costly
      summary: The job's bifurcation diagram (one axis) or regime map (two axes), as SVG
      description: |
        One axis: the X and Y Poincare samples of every finished point against the swept
        parameter (`var` picks the panels), coloured by regime with a legend, a continuation
        "both" job's by branch as the dashboard draws it (up blue, dots left; down orange, dots
        right), or black as the paper prints (`color`); diverged points are crosses along the bottom of the first panel.
        Two axes: one cell per finished point coloured by regime, first axis along x, and beside
        it the heat map of the largest Lyapunov exponent when the job computed it (`var` and
        `color` do not apply). Axes are labelled in the paper's symbols (s, α, β, ζ, f; X, Y).
        A running job is drawn as it stands. The points are read from the database page by page,
        so that the server's memory does not grow with the job. 400 names the parameter at fault
        (`width`, `height` outside 200..=4096, `var`, `color`); 409 when the job has no finished
        point yet.
      parameters:
        - $ref: '#/components/parameters/Width'
        - $ref: '#/components/parameters/Height'
        - name: var
          in: query
          required: false
          description: The Poincare coordinate(s) of a one-axis diagram, X above Y for both.
          schema:
            type: string
            enum: [x, y, both]
            default: both
        - name: color
          in: query
          required: false
          description: Colour samples by regime (with a legend), by branch (a continuation both job's up and down branches in the page's two colours, its default; any other job is drawn by regime), or black.
          schema:
            type: string
            enum: [regime, branch, black]
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The figure.
          content:
            image/svg+xml:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/NotReady'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/attractors:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getAttractors
      x-access: read-costly
      summary: Every finished point's attractor (a two-axis sweep over initial conditions gives the basin map)
      description: |
        Points are grouped into attractors by their Poincare sets (the last 64 rows; a job too
        large to hold those within `--max-analysis-bytes` keeps the most rows that fit, at
        least 16, each set's tolerance then its 64-row window's plus the window's distance to
        the rows kept): two
        points are one attractor when the Hausdorff distance of their sets is within the sum of
        the sets' own tolerances (each the larger of its drift between its two halves and its
        largest nearest-neighbour distance) plus 1e-6 of the orbit's scale; the attractors are
        the connected components of that relation, the same whatever the order of the points
        (all diverged points are one). The regime is a label of an attractor (its points' most
        common regime), not part of its identity.
        `points[i]` is point i's attractor id, null while it is not done or if it failed.
        The job's finished points are read in index order from the database page by page and
        summarised as the job stands (a running job too). 409 `too_many_points` for a job that
        numbers more than 250,000 points (its index bound, refined points included).
        Bounded before any work by the analyses' cost model (409 `analysis_too_expensive`; a
        grouping stops with 409 `too_many_attractors` past its cap), computed under the
        detail permits and stopped when the client goes away; an answer is kept per job
        state (result_seq, done, failed, total) and served again while it is the same
        (`x-analysis-cache: hit`).
      responses:
        '200':
          description: The summary.
          headers:
            x-analysis-cache:
              $ref: '#/components/headers/AnalysisCache'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Attractors'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Unsuitable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
  /api/v1/jobs/{id}/basins:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getBasins
      x-access: read-costly
      summary: Basin fractions per value of a basins job, and the births, vanishings and merges
      description: |
        At each value of the axis the job's K samples (the same K starts at every value) are
        grouped into attractors; each attractor's `share` is its count over the samples
        computed at that value (failed and pending ones are not counted). Attractors keep their
        id from value to value by their sets first (one whose Poincare set is one attractor
        with a previous value's keeps its id, the nearest pairs first), then by their basins
        (the previous value's attractor most of their samples went to, the largest overlaps
        first, equal ones to the nearer sets); `events` lists where one is born, vanishes (its basin taken `into`
        another) or merges into one whose Poincare set covers its own. 409
        `not_a_basins_job` for a job without `basins`.
        The job's finished points are read in index order from the database page by page and
        summarised as the job stands (a running job too). 409 `too_many_points` for a job that
        numbers more than 250,000 points (its index bound, refined points included).
        Bounded before any work by the analyses' cost model (409 `analysis_too_expensive`; a
        grouping stops with 409 `too_many_attractors` past its cap), computed under the
        detail permits and stopped when the client goes away; an answer is kept per job
        state (result_seq, done, failed, total) and served again while it is the same
        (`x-analysis-cache: hit`).
      responses:
        '200':
          description: The summary.
          headers:
            x-analysis-cache:
              $ref: '#/components/headers/AnalysisCache'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/BasinFractions'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Unsuitable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
  /api/v1/jobs/{id}/boundaries:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getBoundaries
      x-access: read-costly
      summary: The regime boundaries of a one-axis job, in axis order
      description: |
        The finished points in axis order (a `refine` job's refined points included, failed
        points left out so that their neighbours bracket across them): each change of regime
        between neighbours is a boundary in [lo, hi]. A point of the convergence mode that
        reached its cap unconverged is no side of a boundary: its neighbours bracket across
        it, and it is counted (`unconverged`, overall and in each bracket). A continuation
        "both" job's boundaries are per branch (`branch`). 409 `not_one_axis` for a two-axis
        or basins job.
        The job's finished points are read in index order from the database page by page and
        summarised as the job stands (a running job too). 409 `too_many_points` for a job that
        numbers more than 250,000 points (its index bound, refined points included).
        Bounded before any work by the analyses' cost model (409 `analysis_too_expensive`; a
        grouping stops with 409 `too_many_attractors` past its cap), computed under the
        detail permits and stopped when the client goes away; an answer is kept per job
        state (result_seq, done, failed, total) and served again while it is the same
        (`x-analysis-cache: hit`).
      responses:
        '200':
          description: The summary.
          headers:
            x-analysis-cache:
              $ref: '#/components/headers/AnalysisCache'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Boundaries'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Unsuitable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
  /api/v1/jobs/{id}/branches:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      operationId: getBranches
      x-access: read-costly
      summary: The two branches of a continuation both job per value, and where they differ (hysteresis)
      description: |
        `pairs`: every grid point once with the regimes its up and down branches ended on
        (null while not done) and whether they went to the same attractor. `intervals`: the
        maximal runs of neighbouring values (along the continuation axis, per value `other` of
        the other axis) where the branches end on different attractors (Poincare sets apart).
        Where a chain's point diverges or fails, the chain's next point restarts from its own
        initial conditions: `lost` marks each such point, `up_restarted` / `down_restarted`
        flag the points after it, and pairs with a restarted point are left out of the
        intervals (they are not the branch continued). 409 `not_a_continuation_both_job` for
        any other job.
        The job's finished points are read in index order from the database page by page and
        summarised as the job stands (a running job too). 409 `too_many_points` for a job that
        numbers more than 250,000 points (its index bound, refined points included).
        Bounded before any work by the analyses' cost model (409 `analysis_too_expensive`; a
        grouping stops with 409 `too_many_attractors` past its cap), computed under the
        detail permits and stopped when the client goes away; an answer is kept per job
        state (result_seq, done, failed, total) and served again while it is the same
        (`x-analysis-cache: hit`).
      responses:
        '200':
          description: The summary.
          headers:
            x-analysis-cache:
              $ref: '#/components/headers/AnalysisCache'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Branches'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Unsuitable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'
  /api/v1/jobs/{id}/points/{index}/figure.png:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/PointIndex'
    get:
      operationId: getPointFigurePng
      x-access: read-costly
      summary: A finished point's four panels, as PNG
      description: |
        The rotor orbit X-Y over the kept window (with the contact circle R = 1), the phase
        plane X-X', the Poincare map X-X' and the power spectrum of X in dB below its strongest
        bin (floored at -80 dB) up to 3x the rotation frequency with its strongest peaks
        labelled, as the dashboard's inspector draws them: the paper's single-point figures for any point, from
        its trajectory recomputed on demand (as `trajectory` and `spectrum`; the same cost cap:
        400 with field `numerics` when the point is too costly). 400 names `width` or `height`
        outside 200..=4096; 409 when the point has not finished, or failed, or is a continuation
        chain's point whose predecessor has not finished (`predecessor_pending`).
      parameters:
        - $ref: '#/components/parameters/Width'
        - $ref: '#/components/parameters/Height'
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The figure.
          content:
            image/png:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/NotReady'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/jobs/{id}/points/{index}/figure.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
      - $ref: '#/components/parameters/PointIndex'
    get:
      operationId: getPointFigureSvg
      x-access: read-costly
      summary: A finished point's four panels, as SVG
      description: |
        The rotor orbit X-Y over the kept window (with the contact circle R = 1), the phase
        plane X-X', the Poincare map X-X' and the power spectrum of X in dB below its strongest
        bin (floored at -80 dB) up to 3x the rotation frequency with its strongest peaks
        labelled, as the dashboard's inspector draws them: the paper's single-point figures for any point, from
        its trajectory recomputed on demand (as `trajectory` and `spectrum`; the same cost cap:
        400 with field `numerics` when the point is too costly). 400 names `width` or `height`
        outside 200..=4096; 409 when the point has not finished, or failed, or is a continuation
        chain's point whose predecessor has not finished (`predecessor_pending`).
      parameters:
        - $ref: '#/components/parameters/Width'
        - $ref: '#/components/parameters/Height'
      responses:
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '200':
          description: The figure.
          content:
            image/svg+xml:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/NotReady'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /api/v1/leases:
    post:
      operationId: leasePoints
      x-access: lease
      summary: Remote workers - lease a batch of queued points (one job, chosen fairly between users)
      description: |
        The lease protocol of `rotorsweep worker` (any authenticated user may run one). The
        answer holds the job's spec, so the worker computes `spec.point(index)` for each leased
        index, and a lease token that renew, complete and release name: 64 hex digits from the
        OS's random number generator (never a sequence number), new at each lease (fencing: a
        lease that expired and whose points were leased again holds none of them). The lease
        belongs to the API token that took it: for any other caller (another user, another
        token of the same user) renew, complete and release answer 404 as for a lease that does
        not exist, and change nothing; the server's own in-process leases belong to no HTTP
        caller. A lease not renewed within its length returns to the queue (and counts as an
        attempt). The points are held under the name `remote:USER:WORKER`. Within a user, jobs
        of higher spec `priority` are leased first; between users, leasing is round robin.
        204 when no point is queued.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/LeaseRequest'
      responses:
        '200':
          description: The lease.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LeaseResponse'
        '204':
          description: No point is queued.
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/leases/{token}/renew:
    parameters:
      - $ref: '#/components/parameters/LeaseToken'
    post:
      operationId: renewLease
      x-access: lease
      summary: Remote workers - extend a lease by the length it was granted
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/LeaseRef'
      responses:
        '200':
          description: Whether the lease still holds a point (false once every point of it was reported). A lease that expired, was released or whose job was deleted is a 404.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [renewed]
                properties:
                  renewed:
                    type: boolean
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/leases/{token}/complete:
    parameters:
      - $ref: '#/components/parameters/LeaseToken'
      - name: job_id
        in: query
        required: false
        description: The lease's job; required with a binary (chunk record) body, ignored with JSON.
        schema:
          type: string
    post:
      operationId: completeLease
      x-access: lease
      summary: Remote workers - report the outcomes of leased points
      description: |
        Each point is either a `result` (the API's point object, floats written so that they
        round-trip) or an `error` message of at most 2000 characters (the point is retried,
        then failed). The report must match its lease, or it is a 400 `report_mismatch` (the
        field names the point at fault) and nothing of it is stored: the lease's job, exactly
        the points the lease still holds, each once; an ok point has `keep` Poincare rows, a
        diverged one at most `keep`; Poincare rows are finite; an ok point's `max_r` is finite
        and within the divergence radius; `rub_fraction` is in 0..=1; `lle` is a finite number
        exactly when the job asks for it and the point did not diverge. The lease is looked up
        before the body is read, and the body may be at most 1 KiB + (16 KiB + 104 * keep
        bytes) per leased point of compact JSON (and 256 MiB): a larger one is a 400
        `report_too_large` without being parsed. A worker whose point's result would not fit
        reports that point as an error instead. Once every point of the lease was reported, a
        repeated report stores nothing (`stored` 0).

        The same report may go as binary, `application/vnd.rotorsweep.chunk` (what
        `rotorsweep worker` sends): the chunk record of the outcomes, with `job_id` in the query.
        It is little-endian: a header `RSC1`, u32 n, u32 flags (0, or 1 when a point has a
        convergence outcome: `numerics.converge`); then columns of n entries
        each: u64 index; u8 outcome (0 ok, 1 diverged, 2 error); u8 presence bits (1 best
        period, 2 stretching, 4 regime LLE, 8 LLE, 16 end state); u8 regime (0 periodic, 1
        quasi-periodic, 2 chaotic, 3 diverged, 255 for an error); u64 diverged period; u32
        regime period; u32 best period; six f64 columns (best residual, stretching, regime LLE,
        LLE, max R, rub fraction); u64 compute ns; u32 Poincare rows; u32 end-state bytes; u32
        error bytes; then each point's Poincare rows (x, xdot, y, ydot, each rows f64), each end
        state, each error message (UTF-8); with flag 1, then n u8 convergence bits (1 present,
        2 converged, 4 residual), n u32 periods, n f64 residuals. A point of the mode reports its
        convergence, a plain point none. An absent value is written as 0, unknown bits and
        trailing bytes are refused, and the record passes the same checks as a JSON report (a
        400 `report_mismatch` naming `points[k]` and the field). Its bound is 12 bytes + (95 +
        8000 + 32 * keep bytes, 13 more with `numerics.converge`, and a continuation's end
        state) per leased point.

        With `serve --verify-fraction F` (default 0), the server recomputes about a fraction F
        of the reported results (chosen by a hash of job id and index, so the same points in
        every run) before storing anything, and compares them bitwise. A mismatch is a 403
        `verification_failed` and nothing of the report is stored; the calling token is
        disabled (every later request with it is a 401, its listing's `state` is `disabled`),
        every result it reported in that job is queued again, its leases end, an audit entry
        `verification_failed` (actor: the token's user; detail: job, index, token id) is
        written, and /metrics counts it (`rotorsweep_verification_failures_total`; every
        comparison in `rotorsweep_verification_checks_total`).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CompleteRequest'
          application/vnd.rotorsweep.chunk:
            schema:
              type: string
              format: binary
      responses:
        '200':
          description: How many points were stored.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [stored]
                properties:
                  stored:
                    type: integer
                    minimum: 0
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/leases/{token}/release:
    parameters:
      - $ref: '#/components/parameters/LeaseToken'
    post:
      operationId: releaseLease
      x-access: lease
      summary: Remote workers - give the lease's unreported points back to the queue
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/LeaseRef'
      responses:
        '204':
          description: Released. The points go back to the queue with their attempt given back (a release is not a failed attempt); the lease ends, and its token names nothing afterwards.
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/users:
    get:
      operationId: listUsers
      x-access: admin
      summary: Every user (admins)
      responses:
        '200':
          description: The users, by id.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [users]
                properties:
                  users:
                    type: array
                    items:
                      $ref: '#/components/schemas/User'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
    post:
      operationId: createUser
      x-access: admin
      summary: Create a user and its first token (admins); the token is shown only here
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewUser'
      responses:
        '201':
          description: The user and its token (named `default`, role `user`).
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [user, token]
                properties:
                  user:
                    $ref: '#/components/schemas/User'
                  token:
                    type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/users/{name}/disable:
    parameters:
      - $ref: '#/components/parameters/UserName'
    post:
      operationId: disableUser
      x-access: admin
      summary: Disable a user (admins) - every token of theirs answers 401 from now on; their jobs stay
      responses:
        '200':
          description: The user after the change.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/User'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/users/{name}/enable:
    parameters:
      - $ref: '#/components/parameters/UserName'
    post:
      operationId: enableUser
      x-access: admin
      summary: Enable a disabled user again (admins)
      responses:
        '200':
          description: The user after the change.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/User'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/tokens:
    get:
      operationId: listTokens
      x-access: member
      summary: The caller's tokens; an admin's without `user` are everyone's
      parameters:
        - name: user
          in: query
          required: false
          description: Whose tokens (a member may only name themselves; 403 otherwise).
          schema:
            type: string
      responses:
        '200':
          description: The tokens, by id (never their text).
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [tokens]
                properties:
                  tokens:
                    type: array
                    items:
                      $ref: '#/components/schemas/Token'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
    post:
      operationId: createToken
      x-access: member
      summary: Create a token for the caller (an admin for anyone); its text is shown only here
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewToken'
      responses:
        '201':
          description: The token's listing and its text (`token`).
          content:
            application/json:
              schema:
                allOf:
                  - $ref: '#/components/schemas/Token'
                  - type: object
                    required: [token]
                    properties:
                      token:
                        type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/tokens/{id}:
    parameters:
      - $ref: '#/components/parameters/TokenId'
    delete:
      operationId: revokeToken
      x-access: member
      summary: Revoke a token (one's own; an admin any) - it answers 401 from now on
      description: |
        Someone else's token is, to a member, a token that does not exist (404): members do not
        learn other users' token ids. Revoking a revoked token again is a 204 that changes
        nothing.
      responses:
        '204':
          description: Revoked.
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/tokens/{id}/pool:
    parameters:
      - $ref: '#/components/parameters/TokenId'
    put:
      operationId: setTokenPool
      x-access: admin
      summary: Make a worker token a pool token (it leases every user's jobs), or not
      description: |
        Who computes whose points is the lab's decision: by default a token leases only its
        own user's jobs. A pool token serves every user's jobs; the results it reports for
        other users' jobs are spot-checked at `serve --verify-fraction` (default 0.05) by a
        choice no client can predict, and shared through the result cache only once verified.
        Only a worker token can be a pool token (409 otherwise).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [pool]
              properties:
                pool:
                  type: boolean
      responses:
        '200':
          description: The token's listing after the change.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Token'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

  /api/v1/audit:
    get:
      operationId: listAudit
      x-access: admin
      summary: The audit log, newest first (admins)
      description: |
        Who did what: submit, pause, resume, cancel, retry, delete, token_create,
        token_revoke, user_add, user_disable, user_enable, verification_failed, errors_refused,
        token_pool. `actor` is the
        user's name, `server` for the server itself, `cli:LOGIN` for the command line.
      parameters:
        - name: actor
          in: query
          required: false
          schema:
            type: string
        - name: action
          in: query
          required: false
          schema:
            type: string
            enum: [submit, pause, resume, cancel, retry, delete, token_create, token_revoke,
                   user_add, user_disable, user_enable, verification_failed, errors_refused,
                   token_pool]
        - name: target
          in: query
          required: false
          description: e.g. `job 12`, `token 3`, `user bob`.
          schema:
            type: string
        - name: since
          in: query
          required: false
          description: Entries at or after this RFC 3339 UTC time.
          schema:
            type: string
        - $ref: '#/components/parameters/Limit'
        - $ref: '#/components/parameters/Offset'
      responses:
        '200':
          description: A page of entries.
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [entries, next_offset]
                properties:
                  entries:
                    type: array
                    items:
                      $ref: '#/components/schemas/AuditEntry'
                  next_offset:
                    type: integer
                    nullable: true
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'

components:
  headers:
    AnalysisCache:
      description: |
        `hit`: the answer was kept from an earlier request while the job's finished points
        are the same; `miss`: computed now.
      schema:
        type: string
        enum: [hit, miss]
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: An API token printed by `rotorsweep user add NAME`.

  parameters:
    UserName:
      name: name
      in: path
      required: true
      description: The user's name.
      schema:
        type: string
    TokenId:
      name: id
      in: path
      required: true
      description: The token's id (a decimal string, from the listing). Anything else is a 404.
      schema:
        type: string
    LeaseToken:
      name: token
      in: path
      required: true
      description: |
        The lease's token (hex). A token that names no lease of the caller, or a body whose
        `job_id` is not the lease's job, is a 404 and changes nothing.
      schema:
        type: string
    JobId:
      name: id
      in: path
      required: true
      description: The job id (a decimal string). Anything else names no job (404).
      schema:
        type: string
    PointIndex:
      name: index
      in: path
      required: true
      description: The point index, from 0 (first sweep axis outermost).
      schema:
        type: integer
        minimum: 0
    Limit:
      name: limit
      in: query
      required: false
      description: The most items in a page.
      schema:
        type: integer
        minimum: 1
        maximum: 1000
        default: 100
    Offset:
      name: offset
      in: query
      required: false
      description: Items to skip.
      schema:
        type: integer
        minimum: 0
        maximum: 9223372036854775807
        default: 0
    Stride:
      name: stride
      in: query
      required: false
      description: Every stride-th step of the kept window.
      schema:
        type: integer
        minimum: 1
        maximum: 1000000
        default: 1

    Width:
      name: width
      in: query
      required: false
      description: The figure's width in pixels (default 1200 for a diagram, 1000 for a point).
      schema:
        type: integer
        minimum: 200
        maximum: 4096
    Height:
      name: height
      in: query
      required: false
      description: The figure's height in pixels (default 900).
      schema:
        type: integer
        minimum: 200
        maximum: 4096

  responses:
    DashboardPage:
      description: |
        The dashboard's one HTML page (every view's address answers it; the script draws the
        view). `Cache-Control: no-cache` with an `ETag`.
      content:
        text/html:
          schema:
            type: string
    JobChanged:
      description: The job after the change.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Job'
    BadRequest:
      description: Invalid request (spec, body or parameter); `field` names the part at fault.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Unauthorized:
      description: No `Authorization` header, or a token that names no user.
      headers:
        WWW-Authenticate:
          schema:
            type: string
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Forbidden:
      description: |
        Signed in, but not allowed: only the job's owner or an admin may change it; only an
        admin may call an admin route or manage another user's tokens; a worker token may only
        use the lease routes.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    NotFound:
      description: No job (or point) with that id (or index).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Unsuitable:
      description: |
        The analysis does not apply to this job (code `not_a_basins_job`,
        `not_a_continuation_both_job`, `not_one_axis`) or the job is too large for it
        (`too_many_points`; `analysis_too_expensive`: the cost model puts the answer past
        `--max-analysis-work` or `--max-analysis-bytes` even with a single attractor (for
        `/attractors`, with sets cut to 16 rows), refused before any work; `too_many_attractors`: the points form more attractors than the
        analysis may, at most `--max-attractors`, fewer for a large job).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    PredecessorPending:
      description: The point belongs to a continuation chain and starts from the end state of its predecessor in the chain, which has not finished yet (code `predecessor_pending`), so its run cannot be recomputed. Code `conflict` when the stored start state is refused (the point itself then failed).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    NotReady:
      description: Nothing finished to draw yet (the job has no finished point, or the point has not finished or failed), or the point belongs to a continuation chain whose predecessor has not finished (code `predecessor_pending`, see PredecessorPending).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Conflict:
      description: The job's state does not allow the change.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    PayloadTooLarge:
      description: The body is larger than 1 MiB.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    UnsupportedMediaType:
      description: The body is not `application/json`.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Unavailable:
      description: |
        `unavailable`: the server is shutting down, or the database stayed busy past the
        server's wait (a request may come back after `Retry-After` seconds).
      headers:
        Retry-After:
          description: Seconds to wait before trying again.
          schema:
            type: integer
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    TooManyRequests:
      description: |
        `rate_limited`: a request budget is spent - the token's (`serve --rate-limit`,
        `--rate-burst`), its user's over all of their tokens (`--user-rate-limit`,
        `--user-rate-burst`), or an anonymous reader's address's (`--anon-rate-limit`,
        `--anon-rate-burst`); come back after `Retry-After` seconds. `quota_exceeded`: a
        per-user limit would be passed - points queued or running (leased) over the user's
        jobs (`serve --max-queued-points`) or jobs not done or cancelled
        (`--max-running-jobs`), by POST /api/v1/jobs, a retry or a resume (the job's owner's
        limits, in force now), or a member's active tokens (`--max-tokens-per-user`, POST
        /api/v1/tokens); `error.limit` names it with its value, the current use and what the
        request asked for, and nothing was created or changed.
      headers:
        Retry-After:
          description: Seconds to wait (rate_limited only).
          schema:
            type: integer
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    InternalError:
      description: The server's own fault (details are in its log, never in the answer).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'

  schemas:
    Attractors:
      type: object
      required: [attractors, points]
      properties:
        attractors:
          type: array
          items:
            type: object
            required: [id, regime, count, poincare]
            properties:
              id: {type: integer, description: "0-based, in the canonical order of the attractors' first sets (sorted by their bounding boxes, then their rows): not the order of the points."}
              regime: {type: string, description: "Its points' most common regime label: period-p, quasi-periodic, chaotic, diverged."}
              count: {type: integer}
              poincare: {type: array, items: {type: array, items: {type: number}, minItems: 4, maxItems: 4}, description: "The representative's Poincare set (its first set in the canonical order), (X, X', Y, Y') rows: the last 64 (fewer if fewer kept; for a job too large to hold 64 a point, the rows it keeps, at least 16)."}
        points:
          type: array
          description: Point i's attractor id; null while not done, failed, or unconverged.
          items: {type: integer, nullable: true}
        unconverged:
          type: integer
          description: >-
            Points of the convergence mode (numerics.converge) that reached their cap without
            converging: in no attractor (their entries in `points` are null). 0 for a job
            without the mode.
    BasinFractions:
      type: object
      required: [param, samples, values, events]
      properties:
        param: {type: string}
        samples: {type: integer, description: K, the samples per value.}
        values:
          type: array
          items:
            type: object
            required: [value, attractors, failed, pending]
            properties:
              value: {type: number}
              failed: {type: integer, description: Samples that failed to compute.}
              pending: {type: integer, description: Samples not finished yet.}
              unconverged: {type: integer, description: "Samples of the convergence mode (numerics.converge) that reached their cap without converging: in no attractor and no share."}
              attractors:
                type: array
                items:
                  type: object
                  required: [id, share, count, regime, poincare]
                  properties:
                    id: {type: integer, description: The same id at every value it persists through.}
                    share: {type: number}
                    count: {type: integer}
                    regime: {type: string}
                    poincare: {type: array, items: {type: array, items: {type: number}, minItems: 4, maxItems: 4}, description: "The representative's Poincare set (its first set in the canonical order), (X, X', Y, Y') rows: the last 64 (fewer if fewer kept)."}
        events:
          type: array
          items:
            type: object
            required: [value, attractor, kind, into]
            properties:
              value: {type: number}
              attractor: {type: integer}
              kind: {type: string, enum: [born, vanished, merged]}
              into: {type: integer, nullable: true}
    Boundaries:
      type: object
      required: [param, points, unconverged, boundaries]
      properties:
        param: {type: string}
        points: {type: integer, description: The finished points with a result that were put in axis order.}
        unconverged: {type: integer, description: "Points of the convergence mode (numerics.converge) that reached their cap without converging: no side of any boundary."}
        boundaries:
          type: array
          items:
            type: object
            required: [from, to, lo, hi, unconverged]
            properties:
              from: {type: string}
              to: {type: string}
              lo: {type: number}
              hi: {type: number}
              unconverged: {type: integer, description: "The unconverged points strictly between lo and hi (their regime unknown; the sides are converged)."}
              branch: {type: string, enum: [up, down], description: Only for a continuation both job.}
    Branches:
      type: object
      required: [param, other, pairs, intervals, lost]
      properties:
        param: {type: string, description: The continuation axis.}
        other:
          type: object
          nullable: true
          description: The other axis of a two-axis sweep (null for one axis).
          properties:
            param: {type: string}
        pairs:
          type: array
          items:
            type: object
            required: [value, other, up, down, same]
            properties:
              value: {type: number}
              other: {type: number, nullable: true}
              up: {type: string, nullable: true}
              down: {type: string, nullable: true}
              same: {type: boolean, nullable: true}
              up_restarted: {type: boolean, description: "The up branch's point comes after a point where its chain lost the branch (diverged or failed): it restarted from its own initial conditions."}
              down_restarted: {type: boolean, description: The same for the down branch.}
        lost:
          type: array
          description: Every point where a chain lost its branch, in chain order (the up chains first).
          items:
            type: object
            required: [branch, value, other, cause]
            properties:
              branch: {type: string, enum: [up, down]}
              value: {type: number}
              other: {type: number, nullable: true}
              cause: {type: string, enum: [diverged, failed]}
        intervals:
          type: array
          items:
            type: object
            required: [first, last, other, same_regime, pairs]
            properties:
              first: {type: number}
              last: {type: number}
              other: {type: number, nullable: true}
              same_regime: {type: integer, description: Values of the run where only the Poincare sets differ.}
              pairs:
                type: array
                items:
                  type: object
                  properties:
                    value: {type: number}
                    up: {type: string}
                    down: {type: string}
    LeaseRequest:
      type: object
      additionalProperties: false
      required: [worker, max_points]
      properties:
        worker:
          type: string
          minLength: 1
          maxLength: 200
          pattern: '^[^\x00-\x1F\x7F-\x9F]*$'
          description: |
            The worker's name (kept with its points and shown with them as
            `remote:{user}:{worker}`): no control characters.
        max_points:
          type: integer
          minimum: 1
          maximum: 1024
        lease_seconds:
          type: integer
          nullable: true
          minimum: 0
          maximum: 18446744073709551615
          description: The lease length asked for; clamped to 5..=3600 (default the server's).
        wait_seconds:
          type: integer
          nullable: true
          minimum: 0
          maximum: 18446744073709551615
          description: >-
            When nothing is queued, hold the request until work arrives or this many seconds
            pass (a long poll), then answer 204; clamped to the server's --max-lease-wait (at
            most 30). Default 0: answer at once.

    LeaseResponse:
      type: object
      additionalProperties: false
      required: [token, job_id, spec, indices, lease_seconds]
      properties:
        token:
          type: string
        job_id:
          type: string
        spec:
          type: object
          description: The job's spec in canonical form.
        indices:
          type: array
          items:
            type: integer
            minimum: 0
        lease_seconds:
          type: integer
        segments:
          description: >-
            For a continuation job: the chain segments the indices make up, each in
            computation order with its start state (hex of the kernel's ContinuationState
            bytes; absent: the first point's own initial conditions). Absent for other jobs.
          type: array
          items:
            type: object
            additionalProperties: false
            required: [indices]
            properties:
              indices:
                type: array
                items:
                  type: integer
                  minimum: 0
              start:
                type: string
                pattern: '^([0-9a-f]{2})*$'

    LeaseRef:
      type: object
      additionalProperties: false
      required: [job_id]
      properties:
        job_id:
          type: string

    CompleteRequest:
      type: object
      additionalProperties: false
      required: [job_id, points]
      properties:
        job_id:
          type: string
        points:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [index]
            description: Exactly one of `result` and `error`.
            properties:
              index:
                type: integer
                minimum: 0
                maximum: 18446744073709551615
              result:
                description: >-
                  The point object of a computed point (null or absent otherwise), the form of
                  the Point schema; without its `poincare` when `poincare_bytes` gives the rows.
                type: object
                nullable: true
              error:
                type: string
                nullable: true
                description: The message of a failed computation (null or absent otherwise).
              compute_ns:
                type: integer
                minimum: 0
                maximum: 18446744073709551615
              end_state:
                type: string
                pattern: '^([0-9a-f]{2})*$'
                description: >-
                  The state a point of a continuation job ended in (hex of the kernel's
                  ContinuationState bytes, at most state_bytes of the job's numerics): required
                  for an ok point of a continuation job, absent otherwise.
              poincare_bytes:
                type: string
                pattern: '^([0-9a-f]{64})*$'
                description: >-
                  The Poincare rows of a computed point as bytes, in place of the result's
                  `poincare`: hex of x, xdot, y and ydot one after the other, each a
                  little-endian 8-byte float (32 bytes a row). Bitwise, and far cheaper to
                  parse than decimal floats; `rotorsweep worker` sends this form.

    Error:
      type: object
      additionalProperties: false
      required: [error]
      properties:
        error:
          type: object
          additionalProperties: false
          required: [code, message, field]
          properties:
            code:
              type: string
              description: |
                Machine-readable: unauthorized, forbidden, not_found, method_not_allowed,
                conflict, invalid_json, out_of_range, too_many_points, unknown_preset,
                invalid_parameter, invalid_body, too_expensive, payload_too_large,
                unsupported_media_type, unavailable, internal, rate_limited, quota_exceeded.
            message:
              type: string
            field:
              type: string
              nullable: true
              description: The dotted path of the field (or the parameter) at fault.
            limit:
              type: object
              additionalProperties: false
              description: With `quota_exceeded` only - the limit that would be passed.
              required: [name, value, current, requested]
              properties:
                name:
                  type: string
                  enum: [queued_points, running_jobs, active_tokens]
                value:
                  type: integer
                current:
                  type: integer
                  description: |
                    The user's use now (queued or running points, jobs not done or cancelled,
                    or active tokens; for a resume, without the job's own).
                requested:
                  type: integer
                  description: |
                    What the request would add (the job's points, or 1 job, or 1 token; for a
                    retry the points it queues again, for a resume the job's points left).

    User:
      type: object
      additionalProperties: false
      required: [id, name, role, created_at, disabled_at, caught_at]
      properties:
        id:
          type: string
        name:
          type: string
        role:
          type: string
          enum: [admin, member]
        created_at:
          type: string
        disabled_at:
          type: string
          nullable: true
        caught_at:
          type: string
          nullable: true
          description: |
            When a result one of the user's workers reported failed a spot check: the user's
            worker tokens were disabled, their unverified results queued again everywhere, and
            no token of theirs leases until an admin enables the user (`POST .../enable`).

    NewUser:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name:
          type: string
          minLength: 1
          maxLength: 64
          pattern: '^[A-Za-z0-9._-]+$'
        admin:
          type: boolean
          default: false

    Token:
      type: object
      required: [id, name, role, pool, user, state, created_at, expires_at, last_used_at, revoked_at]
      properties:
        id:
          type: string
        name:
          type: string
        role:
          type: string
          enum: [user, worker]
          description: "`user`: the user's own rights; `worker`: the lease routes only."
        pool:
          type: boolean
          description: |
            A pool worker token (granted by an admin, `PUT /api/v1/tokens/{id}/pool`): leases
            the points of every user's jobs. Any other token leases only its own user's jobs.
        user:
          type: string
        state:
          type: string
          enum: [active, expired, revoked, disabled]
          description: "`disabled`: the server disabled it after a result it reported failed verification (`serve --verify-fraction`)."
        created_at:
          type: string
        expires_at:
          type: string
          nullable: true
        last_used_at:
          type: string
          nullable: true
          description: Recorded at most once a minute.
        revoked_at:
          type: string
          nullable: true

    NewToken:
      type: object
      additionalProperties: false
      description: Every field may be absent or null (the default).
      properties:
        name:
          type: string
          nullable: true
          minLength: 1
          maxLength: 64
          pattern: '^[A-Za-z0-9._-]+$'
          description: Unique per user (default `token-ID`).
        role:
          type: string
          nullable: true
          enum: [user, worker, null]
          default: user
        expires_in_seconds:
          type: integer
          nullable: true
          minimum: 1
          maximum: 316224000
          description: |
            Default never. A token created with a token that expires expires no later than
            it: a longer expiry is cut to the parent's, and none asked gets the parent's.
        user:
          type: string
          nullable: true
          description: Whose token (admins only; default the caller).

    AuditEntry:
      type: object
      additionalProperties: false
      required: [id, at, actor, action, target, detail]
      properties:
        id:
          type: string
        at:
          type: string
        actor:
          type: string
        action:
          type: string
        target:
          type: string
        detail:
          type: string

    JobState:
      type: string
      enum: [queued, running, paused, done, cancelled]

    Progress:
      type: object
      additionalProperties: false
      required: [total, done, failed, running, queued, cached]
      properties:
        total:
          type: integer
          minimum: 0
          description: |
            All points of the job; a `refine` job's total grows as the server inserts its
            refinement rounds.
        done:
          type: integer
          minimum: 0
          description: Points with a result (ok or diverged), the cached ones included.
        failed:
          type: integer
          minimum: 0
          description: Points that used up their retries.
        running:
          type: integer
          minimum: 0
        queued:
          type: integer
          minimum: 0

    Job:
      type: object
      additionalProperties: false
      required: [id, name, owner, state, progress, created_at, updated_at, result_seq, spec]
      properties:
        id:
          type: string
          description: The job id (decimal digits).
        name:
          type: string
          nullable: true
        owner:
          type: string
        state:
          $ref: '#/components/schemas/JobState'
        progress:
          $ref: '#/components/schemas/Progress'
        created_at:
          type: string
          description: RFC 3339, UTC.
        updated_at:
          type: string
          description: RFC 3339, UTC; the last change of state or progress.
        result_seq:
          type: integer
          description: |
            The completion number of the job's latest stored result (0: none yet); a
            `results.bin` cursor equal to it has every result.
        spec:
          type: object
          description: The job's spec in canonical form (preset, if any, resolved).
        refinement:
          type: object
          additionalProperties: false
          required: [cut_by_quota]
          description: A `refine` job's refinement (absent for other jobs).
          properties:
            cut_by_quota:
              type: boolean
              description: |
                A round was left out because it would have passed the owner's queued-points
                limit (serve --max-queued-points, as it was when the job was submitted): the
                job is done with some brackets wider than the tolerance.

    Me:
      type: object
      additionalProperties: false
      required: [name, admin]
      properties:
        name:
          type: string
          description: The user's name (a job's `owner` is one).
        admin:
          type: boolean
          description: Whether the user may change every job (else only their own).

    ListedJob:
      type: object
      additionalProperties: false
      description: A job of a listing; `spec` and `refinement` only with `spec=true`.
      required: [id, name, owner, state, progress, created_at, updated_at, result_seq]
      properties:
        id:
          type: string
        name:
          type: string
          nullable: true
        owner:
          type: string
        state:
          $ref: '#/components/schemas/JobState'
        progress:
          $ref: '#/components/schemas/Progress'
        created_at:
          type: string
        updated_at:
          type: string
        result_seq:
          type: integer
        spec:
          type: object
        refinement:
          type: object
          additionalProperties: false
          required: [cut_by_quota]
          properties:
            cut_by_quota:
              type: boolean

    JobPage:
      type: object
      additionalProperties: false
      required: [jobs, next_offset]
      properties:
        jobs:
          type: array
          items:
            $ref: '#/components/schemas/ListedJob'
        next_offset:
          type: integer
          nullable: true
          description: The offset of the next page, or null on the last.

    JobSpec:
      type: object
      additionalProperties: false
      description: |
        docs/api.md "Job spec". Every field is optional except `sweep` (unless a preset gives one).
        A field left out takes docs/model.md's value. Rules the schema cannot state and the server
        checks (400 `out_of_range` naming the field): `order` only with operator cfe-euler,
        `memory` only with gl; an axis gives start/stop/step or values, not both; stop >= start;
        every grid value in its parameter's range (alpha in (0, 2), s > 0, beta, zeta, f >= 0);
        the two axes sweep different parameters; the physical set's derived ratios are finite;
        the points number at most the server's limit (400 `too_many_points`). Sweep kinds:
        `continuation` on at most one axis, a model parameter's (not x0, xdot0, y0, ydot0),
        explicit values increasing, not with full-memory GL (give `numerics.memory`), the chain
        no longer than the server's `max_chain_points`, not with `refine` or `basins`;
        `refine` on a one-axis grid (start/stop/step) with 0 < tolerance <= step,
        step / tolerance <= 2^20 and a `jump`, if given, > 0 on a lattice of at most 250,000
        points; `basins` on a one-axis sweep over a model parameter, samples
        in 1..=4096, at least one range, each [lo, hi] finite with lo <= hi, and the grid's
        points times `samples` within the point limit.
      anyOf:
        - required: [sweep]
        - required: [preset]
      properties:
        name:
          type: string
          nullable: true
          maxLength: 200
          pattern: '^[^\x00-\x1F\x7F-\x9F]*$'
          description: |
            A label: at most 200 characters (`serve --max-name-chars`), no control characters
            (400 `out_of_range` on `name`).
        preset:
          type: string
          nullable: true
          description: A paper figure (docs/model.md section 6) whose fields the rest of the spec overrides.
          enum: [fig1, fig2, fig3, fig4, fig5, fig6, fig7, fig8, fig9, fig10, fig11, fig12a,
                 fig12b, fig12c, fig13, fig14, fig15, fig16, fig17, fig18, fig19, fig20, fig21,
                 fig22, fig23, fig24, fig25, fig26, fig27a, fig27b, fig27c, fig27d, fig28, fig29,
                 null]
        model:
          $ref: '#/components/schemas/ModelSpec'
        numerics:
          $ref: '#/components/schemas/NumericsSpec'
        outputs:
          $ref: '#/components/schemas/OutputsSpec'
        priority:
          type: integer
          minimum: -1000
          maximum: 1000
          default: 0
          description: |
            Leasing order among the jobs of one user, higher first (then the oldest job).
            Between users leasing stays round robin, so a priority never takes another user's
            turn.
        sweep:
          type: array
          minItems: 1
          maxItems: 2
          items:
            $ref: '#/components/schemas/Axis'
        refine:
          $ref: '#/components/schemas/Refine'
        basins:
          $ref: '#/components/schemas/Basins'

    Refine:
      type: object
      nullable: true
      additionalProperties: false
      required: [tolerance]
      description: |
        Adaptive boundary refinement of a one-axis grid sweep: neighbours whose regimes differ
        are bisected on a lattice of M = ceil(step / tolerance) sub-steps per grid step until
        the bracket is one sub-step (at most the tolerance). Refined points get the indices
        after the grid's: lattice position q = i M + r (0 < r < M) is index n + i (M-1) + r - 1.
        The server refines: when a job's points are all finished it inserts the next round of
        midpoints as queued points of the job (progress.total grows), computed by the same
        workers, until a round adds nothing; the points equal `rotorsweep sweep`'s. Each round
        counts against the owner's queued-points limit; a round that would pass it is left
        out and the job ends with `refinement.cut_by_quota`. With `jump`, brackets between
        neighbours of one regime whose attractors lie more than `jump` times their size apart
        are bisected too (docs/analysis.md).
      properties:
        tolerance:
          type: number
          minimum: 0
          exclusiveMinimum: true
        jump:
          type: number
          minimum: 0
          exclusiveMinimum: true
          description: |
            Also bisect a bracket between neighbours of one regime whose attractors lie more
            than `jump` times their size L apart (L the larger max R of the two, at least 1,
            the clearance): two cycles whose max R differ by more than jump L, or two Poincare
            sets farther apart (Hausdorff distance in (X, X', Y, Y')) than their identity
            threshold (`/attractors`) plus jump L. A jump between two orbits of one regime,
            which a regime change does not show. Absent: regime changes only. 400
            `out_of_range` on `refine.jump` unless finite and > 0, or when the lattice has more
            than 250,000 points (each round compares every done point's Poincare set).

    Basins:
      type: object
      nullable: true
      additionalProperties: false
      required: [samples]
      description: |
        Basin fractions along a one-axis sweep over a model parameter: at every value, the same
        `samples` initial conditions, drawn uniformly in the ranges given by splitmix64 from
        `seed` (sample j uses outputs 4j+1 ..= 4j+4); a component without a range keeps
        `model.initial`'s value. Point index i * samples + j is sample j at value i.
      properties:
        samples:
          type: integer
          minimum: 1
          maximum: 4096
        seed:
          type: integer
          minimum: 0
          default: 0
        x0:
          $ref: '#/components/schemas/Range'
        xdot0:
          $ref: '#/components/schemas/Range'
        y0:
          $ref: '#/components/schemas/Range'
        ydot0:
          $ref: '#/components/schemas/Range'

    Range:
      type: array
      nullable: true
      description: "[lo, hi], lo <= hi."
      minItems: 2
      maxItems: 2
      items:
        type: number

    InitialSpec:
      type: object
      nullable: true
      additionalProperties: false
      description: |
        The initial conditions (X0, X'0, Y0, Y'0), non-dimensional like the state; each left
        out is 0 (rest). The fractional operators' history before T = 0 is zero.
      properties:
        x:
          type: number
          nullable: true
        xdot:
          type: number
          nullable: true
        y:
          type: number
          nullable: true
        ydot:
          type: number
          nullable: true

    PhysicalSpec:
      type: object
      additionalProperties: false
      description: SI units; zeta, beta, kappa and G derive from these unless given.
      properties:
        M:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        k:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        kc:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        c:
          type: number
          nullable: true
          minimum: 0
        delta:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        e_M:
          type: number
          nullable: true
          minimum: 0
        g:
          type: number
          nullable: true
          minimum: 0

    ModelSpec:
      type: object
      additionalProperties: false
      properties:
        physical:
          $ref: '#/components/schemas/PhysicalSpec'
        alpha:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
          maximum: 2
          exclusiveMaximum: true
        s:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        beta:
          type: number
          nullable: true
          minimum: 0
        zeta:
          type: number
          nullable: true
          minimum: 0
        kappa:
          type: number
          nullable: true
          minimum: 0
        G:
          type: number
          nullable: true
        f:
          type: number
          nullable: true
          minimum: 0
        damping_scale:
          type: string
          nullable: true
          enum: [paper, dimensional, null]
        initial:
          $ref: '#/components/schemas/InitialSpec'

    NumericsSpec:
      type: object
      description: >-
        docs/model.md sections 3-4. Beyond the per-field ranges, one point may take at most
        100,000,000 RK4 steps ((discard + converge cap + keep) * steps_per_period), and a full-memory GL point
        (operator gl, memory null) at most 200,000: a 400 out_of_range with field `numerics`
        (or `numerics.memory`) otherwise.
      additionalProperties: false
      properties:
        operator:
          type: string
          nullable: true
          enum: [cfe-euler, gl, null]
        order:
          type: integer
          nullable: true
          minimum: 1
          maximum: 64
        memory:
          type: integer
          nullable: true
          minimum: 1
          maximum: 18446744073709551615
          description: GL memory length in steps; null for full memory.
        steps_per_period:
          type: integer
          nullable: true
          minimum: 8
          maximum: 4294967295
        discard:
          type: integer
          nullable: true
          minimum: 0
          maximum: 4294967295
        keep:
          type: integer
          nullable: true
          minimum: 1
          maximum: 4294967295
        divergence_radius:
          type: number
          nullable: true
          minimum: 1
          exclusiveMinimum: true
        converge:
          description: >-
            The convergence mode's options (an object, `{}` for the defaults), or `false` for
            the paper's fixed discard. Absent (or null): the fixed discard, except that a new
            analysis job (basins, an axis over an initial condition, a continuation) is
            created with `{}`, which its stored spec then says; `false` is kept in the spec.
          oneOf:
            - $ref: '#/components/schemas/ConvergeSpec'
            - type: boolean
              enum: [false]

    ConvergeSpec:
      type: object
      nullable: true
      additionalProperties: false
      description: >-
        docs/api.md `numerics.converge`, docs/model.md section 4: after the discard, run blocks
        of `block` periods until the last two blocks' Poincare sets differ by at most
        `tolerance` of the orbit's scale beyond their own sampling, or until `cap` periods; then
        the kept window. `{}` takes every default. The cap counts in the job's cost (a point
        may run discard + cap + keep periods). Part of the result cache key when set. The
        default of a new analysis job (basins, basin maps, continuation), written into its
        spec at creation; a plain sweep, and every job stored before the default, keeps the
        fixed discard (and its results and cache keys).
      properties:
        block:
          type: integer
          nullable: true
          minimum: 2
          maximum: 1024
          description: Periods a block, default 64.
        tolerance:
          type: number
          nullable: true
          minimum: 1.0e-12
          maximum: 0.5
          description: The residual that counts as converged, relative to the orbit's scale; default 1e-4.
        cap:
          type: integer
          nullable: true
          minimum: 4
          maximum: 100000
          description: The most periods of the phase, at least two blocks; default 2000.

    Convergence:
      type: object
      additionalProperties: false
      required: [periods, residual, converged]
      description: >-
        How a point of the convergence mode (`numerics.converge`) ended its phase: the periods
        it ran after the discard (whole blocks; fewer if it diverged in them), the last
        residual (null if it diverged before two blocks ran), and whether the residual came
        down to the tolerance (false: the cap was reached, or the point diverged first).
      properties:
        periods:
          type: integer
          minimum: 0
        residual:
          type: number
          nullable: true
        converged:
          type: boolean

    OutputsSpec:
      type: object
      additionalProperties: false
      properties:
        lyapunov:
          type: boolean
          nullable: true

    Axis:
      type: object
      additionalProperties: false
      required: [param]
      properties:
        param:
          type: string
          enum: [s, alpha, beta, zeta, f, x0, xdot0, y0, ydot0]
        start:
          type: number
          nullable: true
        stop:
          type: number
          nullable: true
        step:
          type: number
          nullable: true
          minimum: 0
          exclusiveMinimum: true
        values:
          type: array
          nullable: true
          minItems: 1
          items:
            type: number
        continuation:
          type: string
          nullable: true
          enum: [up, down, both, null]
          description: |
            Each point of this axis starts from its neighbour's final state. "up" and "down"
            number the grid's points as a plain sweep; "both" twice, branch-major (indices
            0..G the up branch, G..2G the down branch of the same grid points); point objects
            then carry "branch".

    PointPage:
      type: object
      additionalProperties: false
      required: [points, next_offset]
      properties:
        points:
          type: array
          items:
            $ref: '#/components/schemas/Point'
        next_offset:
          type: integer
          nullable: true
          minimum: 0

    PointParams:
      type: object
      description: The point's parameters, enough to recompute it exactly.
      required: [s, alpha, beta, zeta, f, kappa, G, damping_scale, operator, steps_per_period,
                 discard, keep, divergence_radius]
      properties:
        s:
          type: number
        alpha:
          type: number
        beta:
          type: number
        zeta:
          type: number
        f:
          type: number
        kappa:
          type: number
        G:
          type: number
        damping_scale:
          type: string
          enum: [paper, dimensional]
        omega_n:
          type: number
          nullable: true
        operator:
          type: string
          enum: [cfe-euler, gl]
        order:
          type: integer
          nullable: true
        memory:
          type: integer
          nullable: true
        steps_per_period:
          type: integer
        discard:
          type: integer
        keep:
          type: integer
        divergence_radius:
          type: number
        lyapunov:
          type: object
          nullable: true
          properties:
            d0:
              type: number
            renormalise_every:
              type: integer
        converge:
          type: object
          description: The point's numerics.converge, resolved (absent without the mode).
          required: [block, tolerance, cap]
          properties:
            block:
              type: integer
            tolerance:
              type: number
            cap:
              type: integer

    Regime:
      type: object
      nullable: true
      required: [kind, label]
      properties:
        kind:
          type: string
          enum: [periodic, quasi-periodic, chaotic, diverged]
        label:
          type: string
          description: period-2, quasi-periodic, chaotic, diverged
        period:
          type: integer
          nullable: true
        best_period:
          type: integer
          nullable: true
        period_residual:
          type: number
          nullable: true
        stretching:
          type: number
          nullable: true
        lle:
          type: number
          nullable: true

    Point:
      type: object
      description: |
        docs/api.md "point object", the same form `rotorsweep sweep --out x.json` writes. A failed
        point has status "failed", an `error` message, empty Poincare arrays and nulls.
      required: [index, params, status, poincare, regime, lle, max_r, rub_fraction]
      properties:
        index:
          type: integer
          minimum: 0
        source:
          description: |
            Where the result came from (points served by the API; `rotorsweep sweep` does not
            write it): computed for this job, or copied from point `index` of job `job` (which
            may since have been deleted: the copy is this job's own) by the shared result cache.
          oneOf:
            - type: object
              additionalProperties: false
              required: [kind]
              properties:
                kind:
                  type: string
                  enum: [computed]
            - type: object
              additionalProperties: false
              required: [kind, job, index]
              properties:
                kind:
                  type: string
                  enum: [cached]
                job:
                  type: string
                index:
                  type: integer
                  minimum: 0
        computed_by:
          description: |
            Who computed the result (or reported the failure), for points served by the API:
            the worker as it leased the point (`local-N` for the server's own workers,
            `remote:{user}:{worker}` for a remote one), the user it acted for (null for the
            server's own), and how far the result is trusted: `local` (the server computed it),
            `verified` (a remote result the server recomputed and found bitwise equal), `owner`
            (reported by the job owner's own worker, unchecked), `pool` (reported by a pool
            worker for another user's job, unchecked), `unknown` (stored before provenance was
            recorded). A cached copy names its origin's. Null for a point stored before
            workers were recorded.
          nullable: true
          type: object
          additionalProperties: false
          required: [worker, user, trust]
          properties:
            worker:
              type: string
            user:
              type: string
              nullable: true
            trust:
              type: string
              enum: [local, verified, owner, pool, unknown]
        params:
          $ref: '#/components/schemas/PointParams'
        status:
          type: string
          enum: [ok, diverged, failed]
        error:
          type: string
        diverged_at_period:
          type: integer
          nullable: true
        poincare:
          type: object
          required: [x, xdot, y, ydot]
          properties:
            x:
              $ref: '#/components/schemas/Floats'
            xdot:
              $ref: '#/components/schemas/Floats'
            y:
              $ref: '#/components/schemas/Floats'
            ydot:
              $ref: '#/components/schemas/Floats'
        regime:
          $ref: '#/components/schemas/Regime'
        lle:
          type: number
          nullable: true
        max_r:
          type: number
          nullable: true
        rub_fraction:
          type: number
          nullable: true
        convergence:
          $ref: '#/components/schemas/Convergence'

    Floats:
      type: array
      items:
        type: number
        nullable: true
        description: Finite numbers; null would stand for a non-finite value.

    Trajectory:
      type: object
      additionalProperties: false
      required: [index, stride, params, status, regime, t, x, xdot, y, ydot]
      properties:
        index:
          type: integer
        stride:
          type: integer
        params:
          $ref: '#/components/schemas/PointParams'
        status:
          type: string
          enum: [ok, diverged]
        regime:
          type: string
          description: The regime label of the recomputed point.
        t:
          $ref: '#/components/schemas/Floats'
        x:
          $ref: '#/components/schemas/Floats'
        xdot:
          $ref: '#/components/schemas/Floats'
        y:
          $ref: '#/components/schemas/Floats'
        ydot:
          $ref: '#/components/schemas/Floats'

    Spectrum:
      type: object
      additionalProperties: false
      required: [index, stride, max_order, params, status, regime, order, power, peaks]
      properties:
        index:
          type: integer
        stride:
          type: integer
        max_order:
          type: number
        params:
          $ref: '#/components/schemas/PointParams'
        status:
          type: string
          enum: [ok, diverged]
        regime:
          type: string
        order:
          $ref: '#/components/schemas/Floats'
        power:
          $ref: '#/components/schemas/Floats'
        peaks:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [order, power]
            properties:
              order:
                type: number
              power:
                type: number
