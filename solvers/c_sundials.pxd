# cython: language_level=3
"""SUNDIALS 6.4 declarations used by the CVODE driver (tier 1: ``cdef extern`` only).

Debian 12 ``libsundials-dev`` 6.4.1: ``sunrealtype`` is double, ``sunindextype`` int64.
Every block is ``nogil`` so the macros (``NV_DATA_S``, ``SM_DATA_D``) can be used in callbacks.
"""
from libc.stdio cimport FILE


cdef extern from "sundials/sundials_types.h" nogil:
    ctypedef double sunrealtype
    ctypedef double realtype
    ctypedef long long sunindextype
    ctypedef int booleantype
    ctypedef int sunbooleantype


cdef extern from "sundials/sundials_context.h" nogil:
    ctypedef struct _SUNContext:
        pass
    ctypedef _SUNContext* SUNContext
    int SUNContext_Create(void* comm, SUNContext* ctx)
    int SUNContext_Free(SUNContext* ctx)


cdef extern from "nvector/nvector_serial.h" nogil:
    # generic N_Vector (sundials_nvector.h, included by nvector_serial.h)
    ctypedef struct _generic_N_Vector:
        pass
    ctypedef _generic_N_Vector* N_Vector
    void N_VDestroy(N_Vector v)
    # serial implementation
    N_Vector N_VNew_Serial(sunindextype vec_length, SUNContext sunctx)
    int N_VEnableFusedOps_Serial(N_Vector v, int tf)
    sunrealtype* NV_DATA_S(N_Vector v)
    sunindextype NV_LENGTH_S(N_Vector v)


cdef extern from "sunmatrix/sunmatrix_dense.h" nogil:
    # generic SUNMatrix (sundials_matrix.h, included by sunmatrix_dense.h)
    ctypedef struct _generic_SUNMatrix:
        pass
    ctypedef _generic_SUNMatrix* SUNMatrix
    void SUNMatDestroy(SUNMatrix A)
    # dense implementation: column-major, SM_DATA_D(A)[j * M + i] = A(i, j)
    SUNMatrix SUNDenseMatrix(sunindextype M, sunindextype N, SUNContext sunctx)
    sunrealtype* SM_DATA_D(SUNMatrix A)
    sunrealtype** SM_COLS_D(SUNMatrix A)
    sunindextype SM_ROWS_D(SUNMatrix A)
    sunindextype SM_COLUMNS_D(SUNMatrix A)


cdef extern from "sundials/sundials_linearsolver.h" nogil:
    # generic SUNLinearSolver: the object and the ops table are public, so a custom solver
    # (SUNLinSolNewEmpty + our own ops) can be built; only the members we use are declared
    ctypedef enum SUNLinearSolver_Type:
        SUNLINEARSOLVER_DIRECT
        SUNLINEARSOLVER_ITERATIVE
        SUNLINEARSOLVER_MATRIX_ITERATIVE
        SUNLINEARSOLVER_MATRIX_EMBEDDED
    ctypedef enum SUNLinearSolver_ID:
        SUNLINEARSOLVER_DENSE
        SUNLINEARSOLVER_CUSTOM

    cdef struct _generic_SUNLinearSolver
    ctypedef _generic_SUNLinearSolver* SUNLinearSolver

    cdef struct _generic_SUNLinearSolver_Ops:
        SUNLinearSolver_Type (*gettype)(SUNLinearSolver)
        SUNLinearSolver_ID (*getid)(SUNLinearSolver)
        int (*initialize)(SUNLinearSolver)
        int (*setup)(SUNLinearSolver, SUNMatrix)
        int (*solve)(SUNLinearSolver, SUNMatrix, N_Vector, N_Vector, sunrealtype)
        sunindextype (*lastflag)(SUNLinearSolver)
        int (*space)(SUNLinearSolver, long int*, long int*)
        int (*free)(SUNLinearSolver)
    ctypedef _generic_SUNLinearSolver_Ops* SUNLinearSolver_Ops

    cdef struct _generic_SUNLinearSolver:
        void* content
        SUNLinearSolver_Ops ops
        SUNContext sunctx

    SUNLinearSolver SUNLinSolNewEmpty(SUNContext sunctx)
    void SUNLinSolFreeEmpty(SUNLinearSolver S)
    int SUNLinSolFree(SUNLinearSolver S)
    int SUNLinSolInitialize(SUNLinearSolver S)
    int SUNLinSolSetup(SUNLinearSolver S, SUNMatrix A)
    int SUNLinSolSolve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol)

    enum:
        SUNLS_SUCCESS
        SUNLS_MEM_NULL
        SUNLS_ILL_INPUT
        SUNLS_MEM_FAIL
        SUNLS_PACKAGE_FAIL_UNREC
        SUNLS_PACKAGE_FAIL_REC
        SUNLS_LUFACT_FAIL


cdef extern from "sunlinsol/sunlinsol_dense.h" nogil:
    SUNLinearSolver SUNLinSol_Dense(N_Vector y, SUNMatrix A, SUNContext sunctx)


cdef extern from "cvode/cvode.h" nogil:
    enum:
        CV_ADAMS
        CV_BDF
        CV_NORMAL
        CV_ONE_STEP

        CV_SUCCESS
        CV_TSTOP_RETURN
        CV_ROOT_RETURN
        CV_WARNING

        CV_TOO_MUCH_WORK
        CV_TOO_MUCH_ACC
        CV_ERR_FAILURE
        CV_CONV_FAILURE
        CV_LINIT_FAIL
        CV_LSETUP_FAIL
        CV_LSOLVE_FAIL
        CV_RHSFUNC_FAIL
        CV_FIRST_RHSFUNC_ERR
        CV_REPTD_RHSFUNC_ERR
        CV_UNREC_RHSFUNC_ERR
        CV_RTFUNC_FAIL
        CV_NLS_INIT_FAIL
        CV_NLS_SETUP_FAIL
        CV_CONSTR_FAIL
        CV_NLS_FAIL
        CV_MEM_FAIL
        CV_MEM_NULL
        CV_ILL_INPUT
        CV_NO_MALLOC
        CV_BAD_K
        CV_BAD_T
        CV_BAD_DKY
        CV_TOO_CLOSE
        CV_VECTOROP_ERR
        CV_PROJ_MEM_NULL
        CV_PROJFUNC_FAIL
        CV_REPTD_PROJFUNC_ERR
        CV_CONTEXT_ERR
        CV_UNRECOGNIZED_ERR

    ctypedef int (*CVRhsFn)(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data)
    ctypedef int (*CVRootFn)(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data)
    ctypedef void (*CVErrHandlerFn)(int error_code, const char* module, const char* function,
                                    char* msg, void* user_data)

    void* CVodeCreate(int lmm, SUNContext sunctx)
    int CVodeInit(void* cvode_mem, CVRhsFn f, sunrealtype t0, N_Vector y0)
    int CVodeReInit(void* cvode_mem, sunrealtype t0, N_Vector y0)
    int CVodeSStolerances(void* cvode_mem, sunrealtype reltol, sunrealtype abstol)
    int CVodeSVtolerances(void* cvode_mem, sunrealtype reltol, N_Vector abstol)

    int CVodeSetErrFile(void* cvode_mem, FILE* errfp)
    int CVodeSetErrHandlerFn(void* cvode_mem, CVErrHandlerFn ehfun, void* eh_data)
    int CVodeSetInitStep(void* cvode_mem, sunrealtype hin)
    int CVodeSetMaxNumSteps(void* cvode_mem, long int mxsteps)
    int CVodeSetMaxOrd(void* cvode_mem, int maxord)
    int CVodeSetStabLimDet(void* cvode_mem, int stldet)
    int CVodeSetLSetupFrequency(void* cvode_mem, long int msbp)
    int CVodeSetDeltaGammaMaxLSetup(void* cvode_mem, sunrealtype dgmax_lsetup)
    int CVodeSetMaxStep(void* cvode_mem, sunrealtype hmax)
    int CVodeSetMaxHnilWarns(void* cvode_mem, int mxhnil)
    int CVodeSetStopTime(void* cvode_mem, sunrealtype tstop)
    int CVodeSetUserData(void* cvode_mem, void* user_data)

    int CVodeRootInit(void* cvode_mem, int nrtfn, CVRootFn g)
    int CVodeSetRootDirection(void* cvode_mem, int* rootdir)
    int CVodeSetNoInactiveRootWarn(void* cvode_mem)

    int CVode(void* cvode_mem, sunrealtype tout, N_Vector yout, sunrealtype* tret, int itask)
    int CVodeGetDky(void* cvode_mem, sunrealtype t, int k, N_Vector dky)

    int CVodeGetNumSteps(void* cvode_mem, long int* nsteps)
    int CVodeGetNumRhsEvals(void* cvode_mem, long int* nfevals)
    int CVodeGetNumLinSolvSetups(void* cvode_mem, long int* nlinsetups)
    int CVodeGetNumErrTestFails(void* cvode_mem, long int* netfails)
    int CVodeGetNumGEvals(void* cvode_mem, long int* ngevals)
    int CVodeGetRootInfo(void* cvode_mem, int* rootsfound)
    int CVodeGetNumNonlinSolvIters(void* cvode_mem, long int* nniters)
    int CVodeGetNumNonlinSolvConvFails(void* cvode_mem, long int* nnfails)
    int CVodeGetCurrentTime(void* cvode_mem, sunrealtype* tcur)
    int CVodeGetLastStep(void* cvode_mem, sunrealtype* hlast)
    int CVodeGetEstLocalErrors(void* cvode_mem, N_Vector ele)
    int CVodeGetErrWeights(void* cvode_mem, N_Vector eweight)
    int CVodeGetLastOrder(void* cvode_mem, int* qlast)
    char* CVodeGetReturnFlagName(long int flag)     # malloc'd: the caller frees it

    void CVodeFree(void** cvode_mem)


cdef extern from "cvode/cvode_ls.h" nogil:
    enum:
        CVLS_SUCCESS
        CVLS_MEM_NULL
        CVLS_LMEM_NULL
        CVLS_ILL_INPUT
        CVLS_MEM_FAIL
        CVLS_PMEM_NULL
        CVLS_JACFUNC_UNRECVR
        CVLS_JACFUNC_RECVR
        CVLS_SUNMAT_FAIL
        CVLS_SUNLS_FAIL

    ctypedef int (*CVLsJacFn)(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix Jac,
                              void* user_data, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3)

    int CVodeSetLinearSolver(void* cvode_mem, SUNLinearSolver LS, SUNMatrix A)
    int CVodeSetJacFn(void* cvode_mem, CVLsJacFn jac)
    int CVodeSetJacEvalFrequency(void* cvode_mem, long int msbj)
    int CVodeGetNumJacEvals(void* cvode_mem, long int* njevals)
    int CVodeGetNumLinRhsEvals(void* cvode_mem, long int* nfevalsLS)
    int CVodeGetLastLinFlag(void* cvode_mem, long int* flag)
    char* CVodeGetLinReturnFlagName(long int flag)  # malloc'd: the caller frees it


cdef extern from "sunnonlinsol/sunnonlinsol_fixedpoint.h" nogil:
    # generic SUNNonlinearSolver (sundials_nonlinearsolver.h) and the fixed-point (functional)
    # iteration, for non-stiff problems: no Jacobian, no linear solver
    ctypedef struct _generic_SUNNonlinearSolver:
        pass
    ctypedef _generic_SUNNonlinearSolver* SUNNonlinearSolver
    SUNNonlinearSolver SUNNonlinSol_FixedPoint(N_Vector y, int m, SUNContext sunctx)
    int SUNNonlinSolFree(SUNNonlinearSolver NLS)


cdef extern from "cvode/cvode.h" nogil:
    int CVodeSetNonlinearSolver(void* cvode_mem, SUNNonlinearSolver NLS)
